//! Bad input, fuzzed (issue 20): the shipped case files, mutated, and `--set` overrides with
//! mutated paths and values, through the whole pre-run path of a run.
//!
//! Every input must be accepted or refused with a [`CaseError`] that names a field of the
//! case file (or the `--set` override) or a line of the file; none may panic (a panic is
//! caught and fails the test with the input), hang (a watchdog stops the test with the input)
//! or allocate without bound (a counting allocator measures the peak of every input).
//! "Accepted" means: parsed and validated ([`Case::from_ron`]) and passed by the particle
//! count and memory check ([`size::check`]); a small accepted case is also built into a
//! solver ([`build::solver`]).
//!
//! `cargo test --release -p sph-cases --test fuzz_input -- --nocapture` prints the counts
//! (docs/validation.md, "Bad input, fuzzed").

mod common;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use sph_cases::build::{self, size};
use sph_cases::case::Case;
use sph_cases::CaseError;
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------------------------
// Memory: every allocation of the test binary is counted, so that the peak of each input is
// known; a single request above `REQUEST_LIMIT` is refused (the process then aborts with the
// size it asked for) rather than let the machine swap.

/// The largest single allocation an input may ask for, bytes.
const REQUEST_LIMIT: usize = 2 << 30;

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(size: usize) {
    let now = CURRENT.fetch_add(size, Ordering::Relaxed) + size;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is passed to the system allocator unchanged; only counters are kept.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > REQUEST_LIMIT {
            return refuse(layout.size());
        }
        let p = System.alloc(layout);
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if layout.size() > REQUEST_LIMIT {
            return refuse(layout.size());
        }
        let p = System.alloc_zeroed(layout);
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > REQUEST_LIMIT {
            return refuse(new_size);
        }
        let p = System.realloc(ptr, layout, new_size);
        if !p.is_null() {
            CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
            grew(new_size);
        }
        p
    }
}

/// Refuses a request above the limit, after printing the input that asked for it (the process
/// then aborts with the size).
fn refuse(size: usize) -> *mut u8 {
    use std::io::Write;
    if let Ok(guard) = INPUT.try_lock() {
        if let Some((_, input)) = guard.as_ref() {
            let mut err = std::io::stderr().lock();
            let _ = writeln!(err, "UNBOUNDED ALLOCATION of {size} bytes for the input:");
            let _ = err.write_all(input.as_bytes());
            let _ = writeln!(err);
        }
    }
    std::ptr::null_mut()
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The memory an input of `len` bytes may use at its peak: a bound proportional to the input
/// (the parsed case holds what the text says) plus the solver of a small case.
fn memory_bound(len: usize) -> usize {
    64 * len + (512 << 20)
}

// ---------------------------------------------------------------------------------------------
// Time: a watchdog thread stops the test binary, printing the input, when one input runs for
// longer than `HANG_LIMIT`.

const HANG_LIMIT: Duration = Duration::from_secs(30);

/// The input being judged and when it started.
static INPUT: Mutex<Option<(Instant, String)>> = Mutex::new(None);

/// Starts the watchdog (once for the binary).
fn watchdog() -> &'static Mutex<Option<(Instant, String)>> {
    static STARTED: std::sync::Once = std::sync::Once::new();
    STARTED.call_once(|| {
        // A caught panic is reported with its input; its message and place suffice here.
        std::panic::set_hook(Box::new(|info| eprintln!("{info}")));
        std::thread::spawn(|| loop {
            std::thread::sleep(Duration::from_millis(500));
            let guard = INPUT.lock().unwrap_or_else(|e| e.into_inner());
            if let Some((start, input)) = guard.as_ref() {
                if start.elapsed() > HANG_LIMIT {
                    eprintln!("HANG: an input ran for more than {HANG_LIMIT:?}:\n{}", shorten(input));
                    std::process::exit(101);
                }
            }
        });
    });
    &INPUT
}

/// The first and last 3000 characters of a long input.
fn shorten(s: &str) -> String {
    let chars: Vec<char> = s.chars().collect();
    if chars.len() <= 6000 {
        return s.to_string();
    }
    let head: String = chars[..3000].iter().collect();
    let tail: String = chars[chars.len() - 3000..].iter().collect();
    format!("{head}\n[... {} characters ...]\n{tail}", chars.len() - 6000)
}

/// The tests of this binary run one at a time, so that each input's memory peak is its own.
static SERIAL: Mutex<()> = Mutex::new(());

// ---------------------------------------------------------------------------------------------
// The inputs: the shipped case files and what is in them.

fn shipped() -> Vec<(String, String)> {
    let dir = common::root().join("cases");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "the shipped case files in {}", dir.display());
    files
        .into_iter()
        .map(|p| (p.file_name().unwrap().to_string_lossy().to_string(), std::fs::read_to_string(&p).unwrap()))
        .collect()
}

/// Where the code of a RON text is: `false` for the bytes of comments and strings.
fn code_mask(b: &[u8]) -> Vec<bool> {
    let mut mask = vec![true; b.len()];
    let mut k = 0;
    while k < b.len() {
        let start = k;
        let end = if b[k] == b'/' && b.get(k + 1) == Some(&b'/') {
            b[k..].iter().position(|&c| c == b'\n').map_or(b.len(), |n| k + n)
        } else if b[k] == b'/' && b.get(k + 1) == Some(&b'*') {
            b[k + 2..].windows(2).position(|w| w == b"*/").map_or(b.len(), |n| k + 2 + n + 2)
        } else if b[k] == b'"' {
            let mut j = k + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            (j + 1).min(b.len())
        } else {
            k += 1;
            continue;
        };
        mask[start..end].iter_mut().for_each(|m| *m = false);
        k = end.max(start + 1);
    }
    mask
}

/// The places of a RON text that the mutations aim at.
#[derive(Debug, Default)]
struct Places {
    /// `name: value` items: (start of the name, start of the value, end of the value, end of
    /// the item with its comma).
    fields: Vec<(usize, usize, usize, usize)>,
    /// Numeric literals.
    numbers: Vec<(usize, usize)>,
    /// Lists: the span of the first element and the end of the list's inside.
    lists: Vec<(usize, usize, usize)>,
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// The end of the value that starts at `k`: the next comma or closing bracket at its depth.
fn value_end(b: &[u8], mask: &[bool], mut k: usize) -> usize {
    let mut depth = 0i32;
    while k < b.len() {
        if mask[k] {
            match b[k] {
                b'(' | b'[' | b'{' => depth += 1,
                b')' | b']' | b'}' if depth == 0 => break,
                b')' | b']' | b'}' => depth -= 1,
                b',' if depth == 0 => break,
                _ => {}
            }
        }
        k += 1;
    }
    k
}

fn places(text: &str) -> Places {
    let b = text.as_bytes();
    let mask = code_mask(b);
    let mut p = Places::default();
    let mut k = 0;
    while k < b.len() {
        if !mask[k] {
            k += 1;
            continue;
        }
        let c = b[k];
        let after_ident = k > 0 && (is_ident(b[k - 1]) || b[k - 1] == b'.');
        if (c.is_ascii_digit() || (c == b'-' && b.get(k + 1).is_some_and(u8::is_ascii_digit))) && !after_ident
        {
            let end = k
                + 1
                + b[k + 1..]
                    .iter()
                    .take_while(|&&c| is_ident(c) || c == b'.' || c == b'-' || c == b'+')
                    .count();
            p.numbers.push((k, end));
            k = end;
            continue;
        }
        if is_ident(c) && !after_ident {
            let end = k + b[k..].iter().take_while(|&&c| is_ident(c)).count();
            let colon = end + b[end..].iter().take_while(|c| c.is_ascii_whitespace()).count();
            if b.get(colon) == Some(&b':') {
                let vstart =
                    colon + 1 + b[colon + 1..].iter().take_while(|c| c.is_ascii_whitespace()).count();
                let vend = value_end(b, &mask, vstart);
                let item_end = if b.get(vend) == Some(&b',') { vend + 1 } else { vend };
                p.fields.push((k, vstart, vend, item_end));
            }
            k = end;
            continue;
        }
        if c == b'[' {
            let first = k + 1 + b[k + 1..].iter().take_while(|c| c.is_ascii_whitespace()).count();
            let end = value_end(b, &mask, first);
            let close = {
                let mut j = end;
                while j < b.len() && !(mask[j] && b[j] == b']') {
                    j = value_end(b, &mask, j + 1);
                }
                j
            };
            if end > first {
                p.lists.push((first, end, close));
            }
        }
        k += 1;
    }
    p
}

/// The names of the fields of the case files, defaults included (as `ron` writes a case).
fn known_fields(bases: &[(String, String)]) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for (_, text) in bases {
        let canonical = Case::from_ron(text).unwrap().to_ron().unwrap();
        names.extend(field_names(&canonical));
    }
    names
}

fn field_names(text: &str) -> Vec<String> {
    let p = places(text);
    p.fields
        .iter()
        .map(|&(s, v, _, _)| text[s..v].trim_end_matches(|c: char| c == ':' || c.is_whitespace()).to_string())
        .collect()
}

// ---------------------------------------------------------------------------------------------
// The mutations.

/// Numbers at and beyond the edges of what a field may hold.
const EXTREMES: &[&str] = &[
    "NaN",
    "inf",
    "-inf",
    "+inf",
    "1e308",
    "-1e308",
    "1e309",
    "1e-320",
    "-1e-320",
    "0",
    "0.0",
    "-0.0",
    "-0",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775808",
    "9223372036854775807",
    "4294967295",
    "4294967296",
    "340282366920938463463374607431768211456",
    "255",
    "256",
    "-1",
    "-1.0",
    "1",
    "1.0",
    "2",
    "3",
    "1e-9",
    "1e9",
    "0x10",
    "1_000",
    "1.",
    ".5",
    "1e",
    "--1",
];

/// Values of other types than the field has.
const OTHER_TYPES: &[&str] = &[
    "\"text\"",
    "\"\"",
    "'c'",
    "true",
    "false",
    "()",
    "[]",
    "[1.0]",
    "[1.0, 2.0, 3.0, 4.0]",
    "[[0.0, 0.0]]",
    "(1.0, 2.0)",
    "(a: 1.0)",
    "{}",
    "{\"k\": 1}",
    "Some(1.0)",
    "Some(Some(1.0))",
    "None",
    "Unknown",
    "Unknown(x: 1)",
    "Tait(gamma: 7.0)",
    "Fixed(10.0)",
    "WendlandC2",
    "Box(min: [0.0, 0.0, 0.0], max: [0.1, 0.1, 0.1])",
    "Cylinder(centre: [0.2, 0.1], radius: 0.05)",
    "b\"bytes\"",
    "r#\"raw\"#",
];

/// Bytes that mean something to RON, and some that do not.
const BYTES: &[u8] = b"()[]{},:\"'/*\\#.-+eE0123456789 \n\tabzSomeNoneinfNaN_r\xff\x00";

#[derive(Debug, Clone)]
enum Mutation {
    DeleteField(prop::sample::Index),
    DuplicateField(prop::sample::Index),
    RenameField(prop::sample::Index, String),
    SwapType(prop::sample::Index, &'static str),
    Extreme(prop::sample::Index, &'static str),
    Number(prop::sample::Index, f64),
    Integer(prop::sample::Index, i128),
    Insert(prop::sample::Index, Vec<u8>),
    Overwrite(prop::sample::Index, Vec<u8>),
    Truncate(prop::sample::Index),
    Repeat(prop::sample::Index, usize),
    Nest(prop::sample::Index, usize),
}

fn bytes() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        6 => prop::collection::vec(prop::sample::select(BYTES), 1..6),
        1 => prop::collection::vec(any::<u8>(), 1..6),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    use prop::sample::{select, Index};
    prop_oneof![
        3 => any::<Index>().prop_map(Mutation::DeleteField),
        1 => any::<Index>().prop_map(Mutation::DuplicateField),
        1 => (any::<Index>(), "[a-z_]{1,12}").prop_map(|(i, s)| Mutation::RenameField(i, s)),
        3 => (any::<Index>(), select(OTHER_TYPES)).prop_map(|(i, s)| Mutation::SwapType(i, s)),
        5 => (any::<Index>(), select(EXTREMES)).prop_map(|(i, s)| Mutation::Extreme(i, s)),
        2 => (any::<Index>(), any::<f64>()).prop_map(|(i, x)| Mutation::Number(i, x)),
        1 => (any::<Index>(), any::<i128>()).prop_map(|(i, x)| Mutation::Integer(i, x)),
        2 => (any::<Index>(), bytes()).prop_map(|(i, b)| Mutation::Insert(i, b)),
        2 => (any::<Index>(), bytes()).prop_map(|(i, b)| Mutation::Overwrite(i, b)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
        1 => (any::<Index>(), 0usize..40).prop_map(|(i, n)| Mutation::Repeat(i, n)),
        1 => (any::<Index>(), 1usize..300).prop_map(|(i, n)| Mutation::Nest(i, n)),
    ]
}

fn splice(text: &[u8], (start, end): (usize, usize), with: &[u8]) -> Vec<u8> {
    [&text[..start], with, &text[end..]].concat()
}

/// Applies a mutation to text (bytes, since a mutation may leave UTF-8); a mutation with no
/// place to aim at in the text leaves it as it is.
fn apply(text: &[u8], m: &Mutation) -> Vec<u8> {
    let Ok(s) = std::str::from_utf8(text) else {
        return match m {
            Mutation::Truncate(i) => text[..i.index(text.len() + 1)].to_vec(),
            _ => text.to_vec(),
        };
    };
    let p = places(s);
    let pick =
        |v: &Vec<(usize, usize)>, i: &prop::sample::Index| (!v.is_empty()).then(|| v[i.index(v.len())]);
    let fields = |i: &prop::sample::Index| (!p.fields.is_empty()).then(|| p.fields[i.index(p.fields.len())]);
    let value = |i: &prop::sample::Index| fields(i).map(|(_, v, e, _)| (v, e));
    let at = |i: &prop::sample::Index| i.index(text.len() + 1);
    let replaced = |span: Option<(usize, usize)>, with: &str| match span {
        Some(span) => splice(text, span, with.as_bytes()),
        None => text.to_vec(),
    };
    match m {
        Mutation::DeleteField(i) => replaced(fields(i).map(|(s, _, _, e)| (s, e)), ""),
        Mutation::DuplicateField(i) => match fields(i) {
            Some((s, _, _, e)) => splice(text, (e, e), format!(" {}", &s_text(s, e, text)).as_bytes()),
            None => text.to_vec(),
        },
        Mutation::RenameField(i, name) => {
            replaced(fields(i).map(|(s, v, _, _)| (s, s + name_len(text, s, v))), name)
        }
        Mutation::SwapType(i, with) => replaced(value(i), with),
        Mutation::Extreme(i, with) => replaced(pick(&p.numbers, i), with),
        Mutation::Number(i, x) => replaced(pick(&p.numbers, i), &format!("{x:?}")),
        Mutation::Integer(i, x) => replaced(pick(&p.numbers, i), &x.to_string()),
        Mutation::Insert(i, b) => splice(text, (at(i), at(i)), b),
        Mutation::Overwrite(i, b) => {
            let start = at(i);
            splice(text, (start, (start + b.len()).min(text.len())), b)
        }
        Mutation::Truncate(i) => text[..at(i)].to_vec(),
        Mutation::Repeat(i, n) => repeat_first(text, &p.lists, i, *n),
        Mutation::Nest(i, n) => {
            let (open, close) = [("[", "]"), ("(", ")"), ("Some(", ")")][n % 3];
            replaced(value(i), &format!("{}1.0{}", open.repeat(*n), close.repeat(*n)))
        }
    }
}

fn s_text(s: usize, e: usize, text: &[u8]) -> String {
    String::from_utf8_lossy(&text[s..e]).to_string()
}

fn name_len(text: &[u8], s: usize, v: usize) -> usize {
    text[s..v].iter().take_while(|&&c| is_ident(c)).count()
}

/// The list at `i` with its first element repeated `n` more times.
fn repeat_first(text: &[u8], lists: &[(usize, usize, usize)], i: &prop::sample::Index, n: usize) -> Vec<u8> {
    if lists.is_empty() {
        return text.to_vec();
    }
    let (first, end, _) = lists[i.index(lists.len())];
    let element = &text[first..end];
    let mut extra = Vec::with_capacity((element.len() + 2) * n);
    for _ in 0..n {
        extra.extend_from_slice(b", ");
        extra.extend_from_slice(element);
    }
    splice(text, (end, end), &extra)
}

// ---------------------------------------------------------------------------------------------
// The oracle.

/// What became of an input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    /// Not UTF-8: refused by reading the file, naming it.
    NotText,
    /// Refused by the parser (the error names a line).
    Parse,
    /// Refused by the range checks (the error names the field).
    Invalid,
    /// Refused by the particle count or memory check (the error names `dp`).
    TooBig,
    /// Accepted; `true` when also built into a solver.
    Accepted(bool),
}

#[derive(Debug, Default)]
struct Counts {
    tried: usize,
    not_text: usize,
    parse: usize,
    invalid: usize,
    too_big: usize,
    accepted: usize,
    built: usize,
    build_refused: usize,
    peak: usize,
}

impl Counts {
    fn add(&mut self, o: Outcome) {
        self.tried += 1;
        match o {
            Outcome::NotText => self.not_text += 1,
            Outcome::Parse => self.parse += 1,
            Outcome::Invalid => self.invalid += 1,
            Outcome::TooBig => self.too_big += 1,
            Outcome::Accepted(built) => {
                self.accepted += 1;
                self.built += built as usize;
            }
        }
    }

    fn print(&self, what: &str, elapsed: Duration) {
        println!(
            "fuzz {what}: {} inputs, {} accepted ({} built into a solver, {} refused at the build), \
             {} refused: {} parse errors, {} invalid fields, {} too many particles, {} not UTF-8; \
             0 panics, peak memory of one input {:.1} MiB, {:.1} s",
            self.tried,
            self.accepted,
            self.built,
            self.build_refused,
            self.parse + self.invalid + self.too_big + self.not_text,
            self.parse,
            self.invalid,
            self.too_big,
            self.not_text,
            self.peak as f64 / (1u64 << 20) as f64,
            elapsed.as_secs_f64()
        );
    }
}

/// The memory the size check is given, bytes: the machine of the CI, not the one running.
const MEMORY: u64 = 16 << 30;

/// Cases below this many particles are built into a solver.
const BUILD_BELOW: u64 = 20_000;

/// Whether an error message names a field or a line: the path of an invalid field must be
/// made of field names of the schema (or of the text), the value and what is allowed given.
fn check_error(e: &CaseError, text: &str, known: &BTreeSet<String>) -> Result<Outcome, String> {
    match e {
        CaseError::Parse(m) => {
            let line = m
                .strip_prefix("line ")
                .and_then(|r| r.split([',', ':']).next())
                .and_then(|n| n.parse::<usize>().ok());
            match line {
                Some(n) if n >= 1 && n <= text.lines().count() + 1 => Ok(Outcome::Parse),
                _ => Err(format!("a parse error without a line in the file: {m}")),
            }
        }
        CaseError::Invalid { field, value, allowed } => {
            let names: Vec<&str> = field.split('.').map(|s| s.split('[').next().unwrap_or("")).collect();
            let named = names.iter().all(|n| known.contains(*n) || (!n.is_empty() && text.contains(n)));
            if field.is_empty() || !named || value.is_empty() || allowed.is_empty() {
                return Err(format!(
                    "an error without a field of the case, its value or what is allowed: {e}"
                ));
            }
            Ok(Outcome::Invalid)
        }
        other => Err(format!("an error of an unexpected kind before the run: {other}")),
    }
}

/// Parse, validate, count: what a run does before it allocates its particles.
fn pre_run(text: &str) -> Result<(Case, u64), CaseError> {
    let case = Case::from_ron(text)?;
    let n = match case.dimension {
        2 => size::check::<2>(&case, Some(MEMORY))?,
        _ => size::check::<3>(&case, Some(MEMORY))?,
    };
    Ok((case, n.total()))
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

/// Judges one input; `build` says whether a small accepted case may be built.
fn judge(text: &str, known: &BTreeSet<String>, build: bool, counts: &mut Counts) -> Result<Outcome, String> {
    let result = catch_unwind(AssertUnwindSafe(|| pre_run(text)))
        .map_err(|p| format!("PANIC: {}", panic_message(p)))?;
    let (case, total) = match result {
        Ok(ok) => ok,
        Err(e @ CaseError::Invalid { .. }) if size_error(&e) => return Ok(Outcome::TooBig),
        Err(e) => return check_error(&e, text, known),
    };
    if !(build && total < BUILD_BELOW) {
        return Ok(Outcome::Accepted(false));
    }
    let built = catch_unwind(AssertUnwindSafe(|| match case.dimension {
        2 => build::solver::<2>(&case).map(|_| ()),
        _ => build::solver::<3>(&case).map(|_| ()),
    }))
    .map_err(|p| format!("PANIC in the build: {}", panic_message(p)))?;
    match built {
        Ok(()) => Ok(Outcome::Accepted(true)),
        Err(e) => {
            counts.build_refused += 1;
            // The run's own check of the state at t = 0 (the density band), named with the
            // particle and its density: an error, not a panic.
            println!("build refused an accepted case: {e}");
            Ok(Outcome::Accepted(false))
        }
    }
}

fn size_error(e: &CaseError) -> bool {
    matches!(e, CaseError::Invalid { field, allowed, .. } if field == "dp" && (allowed.contains("particles") || allowed.contains("GiB")))
}

/// Judges an input of bytes: text goes through [`judge`]; other bytes through a file, which a
/// run reads with [`Case::from_file`].
fn judge_bytes(
    bytes: &[u8],
    known: &BTreeSet<String>,
    build: bool,
    counts: &mut Counts,
) -> Result<Outcome, String> {
    match std::str::from_utf8(bytes) {
        Ok(text) => judge(text, known, build, counts),
        Err(_) => {
            let path = std::env::temp_dir().join(format!("naval-sph-fuzz-{}.ron", std::process::id()));
            std::fs::write(&path, bytes).unwrap();
            let r = catch_unwind(|| Case::from_file(&path))
                .map_err(|p| format!("PANIC: {}", panic_message(p)))?;
            let _ = std::fs::remove_file(&path);
            match r {
                Err(CaseError::Io { path: p, .. }) if p.contains("naval-sph-fuzz") => Ok(Outcome::NotText),
                other => Err(format!("bytes that are not UTF-8 read as {other:?}")),
            }
        }
    }
}

/// Runs `cases` inputs of `strategy` (base file, mutations) through the oracle, with the
/// watchdog and the memory bound, and returns the counts.
fn fuzz<S>(cases: u32, seed: u64, strategy: S, build_limit: usize, bases: &[(String, String)]) -> Counts
where
    S: Strategy<Value = (usize, Vec<Mutation>)>,
{
    let known = known_fields(bases);
    let current = watchdog();
    let counts = Mutex::new(Counts::default());
    let config = Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 200,
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    let result = runner.run(&strategy, |(base, mutations)| {
        let (name, text) = &bases[base];
        let mut bytes = text.as_bytes().to_vec();
        for m in &mutations {
            bytes = apply(&bytes, m);
        }
        let shown = String::from_utf8_lossy(&bytes).to_string();
        *current.lock().unwrap() = Some((Instant::now(), shown.clone()));
        let mut c = counts.lock().unwrap();
        let build = c.built < build_limit;
        let before = CURRENT.load(Ordering::Relaxed);
        PEAK.store(before, Ordering::Relaxed);
        let outcome = judge_bytes(&bytes, &known, build, &mut c);
        let peak = PEAK.load(Ordering::Relaxed).saturating_sub(before);
        *current.lock().unwrap() = None;
        let fail = |why: String| {
            TestCaseError::fail(format!(
                "{why}\nbase {name}, mutations {mutations:?}, input:\n{}",
                shorten(&shown)
            ))
        };
        let outcome = outcome.map_err(fail)?;
        if peak > memory_bound(bytes.len()) {
            return Err(fail(format!("{peak} bytes at the peak for {} bytes of input", bytes.len())));
        }
        c.peak = c.peak.max(peak);
        c.add(outcome);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    counts.into_inner().unwrap()
}

fn mutated(bases: usize, max_mutations: usize) -> impl Strategy<Value = (usize, Vec<Mutation>)> {
    (0..bases, prop::collection::vec(mutation(), 1..=max_mutations))
}

#[test]
fn mutated_case_files_are_accepted_or_refused_naming_the_field() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let bases = shipped();
    let start = Instant::now();
    let counts = fuzz(10_000, 20, mutated(bases.len(), 3), 200, &bases);
    counts.print("case files", start.elapsed());
    assert_eq!(counts.tried, 10_000);
    assert!(counts.accepted > 0 && counts.parse > 0 && counts.invalid > 0, "{counts:?}");
}

#[test]
fn huge_lists_in_case_files_are_refused_or_accepted_in_bounded_time_and_memory() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let bases = shipped();
    let start = Instant::now();
    let strategy = (0..bases.len(), any::<prop::sample::Index>())
        .prop_map(|(b, i)| (b, vec![Mutation::Repeat(i, 1_000_000)]));
    let counts = fuzz(24, 21, strategy, 0, &bases);
    counts.print("case files, a list repeated 10^6 times", start.elapsed());
    assert_eq!(counts.tried, 24);
}

// ---------------------------------------------------------------------------------------------
// `--set FIELD=VALUE` overrides, with mutated paths and values.

/// Paths of the shipped cases' fields (each reaches a field in some of them).
const PATHS: &[&str] = &[
    "name",
    "description",
    "dimension",
    "dp",
    "h_over_dp",
    "rho0",
    "gravity",
    "gravity[0]",
    "gravity[1]",
    "gravity[2]",
    "kernel",
    "eos",
    "eos.gamma",
    "eos.sound_speed",
    "viscosity",
    "viscosity.alpha",
    "viscosity.nu",
    "density_diffusion",
    "density_diffusion.delta",
    "boundary",
    "wall_slip",
    "integrator",
    "integrator.corrector_every",
    "cfl",
    "end_time",
    "output_interval",
    "diagnostics_interval",
    "reorder_every",
    "density_band",
    "geometry",
    "geometry.tank_min",
    "geometry.tank_max[0]",
    "geometry.closed_top",
    "geometry.headroom",
    "geometry.wall_layers",
    "geometry.periodic",
    "geometry.bodies",
    "geometry.bodies[0]",
    "geometry.bodies[0].chord",
    "geometry.bodies[0].radius",
    "geometry.bodies[0].centre[1]",
    "geometry.bodies[0].code",
    "geometry.fluid",
    "geometry.fluid[0].min",
    "geometry.fluid[0].max[1]",
    "geometry.fluid[0].velocity",
    "geometry.fluid[0].surface",
    "geometry.fluid[0].pressure",
    "geometry.open_boundaries[0].layers",
    "geometry.open_boundaries[0].normal",
    "geometry.open_boundaries[1].velocity",
    "gauges",
    "gauges[0].position",
    "gauges[0].step",
    "gauges[0].name",
    "front",
    "validation",
    "validation.level",
    "validation.paths[0]",
    "validation.t_range",
    "refinement",
    "refinement.regions[0].level",
    "shifting",
    "force_coefficients",
    "force_coefficients.speed",
];

#[derive(Debug, Clone)]
enum PathMutation {
    Keep,
    Insert(prop::sample::Index, char),
    Cut(prop::sample::Index),
    Index(u128),
    Any(String),
}

fn mutate_path(path: &str, m: &PathMutation) -> String {
    let at = |i: &prop::sample::Index| {
        let k = i.index(path.len() + 1);
        (0..=k).rev().find(|&k| path.is_char_boundary(k)).unwrap_or(0)
    };
    match m {
        PathMutation::Keep => path.to_string(),
        PathMutation::Insert(i, c) => format!("{}{c}{}", &path[..at(i)], &path[at(i)..]),
        PathMutation::Cut(i) => path[..at(i)].to_string(),
        PathMutation::Index(k) => format!("{path}[{k}]"),
        PathMutation::Any(s) => s.clone(),
    }
}

fn path_mutation() -> impl Strategy<Value = PathMutation> {
    use prop::sample::Index;
    prop_oneof![
        6 => Just(PathMutation::Keep),
        2 => (any::<Index>(), prop::sample::select(&b"[].0_a9 ]x[-"[..])).prop_map(|(i, c)| PathMutation::Insert(i, c as char)),
        1 => (any::<Index>(), any::<char>()).prop_map(|(i, c)| PathMutation::Insert(i, c)),
        1 => any::<Index>().prop_map(PathMutation::Cut),
        1 => prop_oneof![Just(0u128), Just(1), Just(7), Just(u64::MAX as u128), Just(u128::MAX), any::<u128>()].prop_map(PathMutation::Index),
        1 => "[a-z_.\\[\\]0-9]{0,24}".prop_map(PathMutation::Any),
    ]
}

fn override_value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(EXTREMES).prop_map(String::from),
        3 => prop::sample::select(&["0.005", "0.01", "0.5", "2.0", "true", "false", "Dynamic", "Adami", "None", "[0.0, -9.81]"][..]).prop_map(String::from),
        3 => prop::sample::select(OTHER_TYPES).prop_map(String::from),
        1 => any::<f64>().prop_map(|x| format!("{x:?}")),
        2 => prop::collection::vec(prop::sample::select(BYTES), 1..12).prop_map(|b| String::from_utf8_lossy(&b).to_string()),
        1 => ".{0,16}",
        1 => Just("1.0 /* comment */".to_string()),
        1 => Just("0.01, dp: 2.0".to_string()),
        1 => Just("1.0) , (".to_string()),
        1 => Just("r#\"x\", dp: 5.0, y: \"#".to_string()),
    ]
}

fn sets() -> impl Strategy<Value = (usize, Vec<(String, String)>)> {
    let one = (prop::sample::select(PATHS), path_mutation(), override_value())
        .prop_map(|(p, m, v)| (mutate_path(p, &m), v));
    (0usize..64, prop::collection::vec(one, 1..=3))
}

fn judge_overrides(
    path: &std::path::Path,
    sets: &[(String, String)],
    known: &BTreeSet<String>,
) -> Result<Outcome, String> {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let case = Case::from_file_with(path, sets)?;
        match case.dimension {
            2 => size::check::<2>(&case, Some(MEMORY)),
            _ => size::check::<3>(&case, Some(MEMORY)),
        }
    }))
    .map_err(|p| format!("PANIC: {}", panic_message(p)))?;
    match result {
        Ok(_) => Ok(Outcome::Accepted(false)),
        Err(e) if size_error(&e) => Ok(Outcome::TooBig),
        Err(CaseError::Invalid { field, value, allowed }) if field.starts_with("--set") => {
            let named =
                sets.iter().any(|(p, _)| field == "--set" && value == *p || field == format!("--set {p}"));
            if named && !allowed.is_empty() {
                Ok(Outcome::Invalid)
            } else {
                Err(format!(
                    "an override error that does not name the override: {field}: {value} ({allowed})"
                ))
            }
        }
        Err(e) => {
            let text: String = sets.iter().map(|(p, v)| format!("{p}={v}\n")).collect();
            check_error(&e, &text, known)
        }
    }
}

#[test]
fn mutated_overrides_are_accepted_or_refused_naming_the_override() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let bases = shipped();
    let known = known_fields(&bases);
    let dir = common::root().join("cases");
    let start = Instant::now();
    let current = watchdog();
    let counts = Mutex::new(Counts::default());
    let config =
        Config { cases: 2_000, rng_seed: RngSeed::Fixed(22), failure_persistence: None, ..Config::default() };
    let result = TestRunner::new(config).run(&sets(), |(base, sets)| {
        let (name, _) = &bases[base % bases.len()];
        let shown = format!("{name} with {sets:?}");
        *current.lock().unwrap() = Some((Instant::now(), shown.clone()));
        let before = CURRENT.load(Ordering::Relaxed);
        PEAK.store(before, Ordering::Relaxed);
        let outcome = judge_overrides(&dir.join(name), &sets, &known);
        let peak = PEAK.load(Ordering::Relaxed).saturating_sub(before);
        *current.lock().unwrap() = None;
        let fail = |why: String| TestCaseError::fail(format!("{why}\ninput: {shown}"));
        let outcome = outcome.map_err(fail)?;
        if peak > memory_bound(0) {
            return Err(fail(format!("{peak} bytes at the peak")));
        }
        let mut c = counts.lock().unwrap();
        c.peak = c.peak.max(peak);
        c.add(outcome);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let counts = counts.into_inner().unwrap();
    counts.print("--set overrides", start.elapsed());
    assert_eq!(counts.tried, 2_000);
}

#[test]
fn mutated_assignments_are_split_or_refused() {
    let start = Instant::now();
    let counts = Mutex::new((0usize, 0usize));
    let config =
        Config { cases: 1_000, rng_seed: RngSeed::Fixed(23), failure_persistence: None, ..Config::default() };
    let result = TestRunner::new(config).run(&".{0,24}", |s| {
        let r = catch_unwind(|| sph_cases::overrides::parse_assignment(&s))
            .map_err(|p| TestCaseError::fail(format!("PANIC: {} for {s:?}", panic_message(p))))?;
        let mut c = counts.lock().unwrap();
        match r {
            Ok(_) => c.0 += 1,
            Err(e) => {
                prop_assert!(e.to_string().contains("--set"), "{e}");
                c.1 += 1;
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (split, refused) = counts.into_inner().unwrap();
    println!(
        "fuzz --set FIELD=VALUE strings: {} inputs, {split} split, {refused} refused naming --set, 0 panics, {:.1} s",
        split + refused,
        start.elapsed().as_secs_f64()
    );
}
