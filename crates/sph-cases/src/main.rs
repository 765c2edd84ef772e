//! `sph-cases`: run naval-sph cases from RON case files.

use clap::{Parser, Subcommand};
use sph_cases::overrides::parse_assignment;
use sph_cases::run::{run_file_with, CheckpointEvery, ResumeOptions, RunOptions};
use sph_cases::CaseError;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Prints a line to stdout, as `println!` does, except that a reader that has gone away
/// (`sph-cases ... | head`) ends the program quietly, as Unix tools do, instead of a panic.
/// Every command writes its files before it prints, so nothing is lost.
macro_rules! say {
    ($($arg:tt)*) => { say(format_args!($($arg)*)) };
}

fn say(line: std::fmt::Arguments) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(line).and_then(|()| out.write_all(b"\n")) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}

#[derive(Parser)]
#[command(name = "sph-cases", version, about = "Weakly compressible SPH for free-surface naval flows")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file.
    Run {
        /// The case file (RON), e.g. cases/dam_break_2d.ron.
        case: PathBuf,
        /// Output folder (default: out/<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override the case's end time, s.
        #[arg(long)]
        end_time: Option<f64>,
        /// Stop after this many steps.
        #[arg(long)]
        max_steps: Option<u64>,
        /// Do not write VTK snapshots.
        #[arg(long)]
        no_vtk: bool,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Override a case field, FIELD=VALUE in RON (repeatable), e.g. `--set dp=0.003`,
        /// `--set boundary=Dynamic`, `--set geometry.closed_top=true`.
        #[arg(long = "set", value_name = "FIELD=VALUE")]
        sets: Vec<String>,
        /// Write a checkpoint every T seconds of simulated time (default: one every 10
        /// minutes of wall-clock time); the newest two are kept in OUT/checkpoints.
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
    },
    /// Continue a run from the newest checkpoint in its folder (after Ctrl-C, SIGTERM, a
    /// kill or a reboot): every output continues where the checkpoint left it, and the run
    /// takes the steps it would have taken without the interruption.
    Resume {
        /// The run's output folder, e.g. out/dam_break_2d.
        run_dir: PathBuf,
        /// Resume from this checkpoint file instead of the newest.
        #[arg(long)]
        from: Option<PathBuf>,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Measure the boundary-layer artefact of every wall model: runs a still tank, a still
    /// tank with bodies and a periodic Poiseuille channel with each model and writes
    /// artefact.md, artefact.csv, artefact_bins.csv and artefact.png.
    Artefact {
        /// The still-tank case (2D): tank-wall gaps and hydrostatic wall pressure.
        #[arg(default_value = "cases/still_water_2d.ron")]
        tank: PathBuf,
        /// The still tank with bodies (2D): body gaps and effective thickness.
        #[arg(default_value = "cases/artefact_bodies_2d.ron")]
        bodies: PathBuf,
        /// The Poiseuille channel case (2D, periodic in x, floor and lid, laminar viscosity).
        #[arg(default_value = "cases/poiseuille_2d.ron")]
        channel: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/artefact")]
        out: PathBuf,
        /// Divide dp of both cases by this factor (1: the case files' resolution).
        #[arg(long, default_value_t = 1.0)]
        refine: f64,
        /// Wall models to run (default all): Dynamic, Monaghan, Mdbc, Adami.
        #[arg(long = "model", value_name = "NAME")]
        models: Vec<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Run a wave-train case (a NACA foil under a free surface) at several submergences and
    /// write sweep.csv, sweep.md, sweep_height.png and sweep_log.png: wave height and
    /// ln(A / Gamma) against depth, and the fitted slope beside -g / U^2.
    Sweep {
        /// The case file, e.g. cases/duncan_hydrofoil_2d.ron.
        case: PathBuf,
        /// Submergence of the foil's pivot below the undisturbed level, m (repeatable; at
        /// least two).
        #[arg(long = "submergence", value_name = "H", required = true)]
        submergences: Vec<f64>,
        /// Output folder.
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Override a case field, FIELD=VALUE in RON (repeatable), as for `run`.
        #[arg(long = "set", value_name = "FIELD=VALUE")]
        sets: Vec<String>,
        /// Hide the progress bars.
        #[arg(long)]
        quiet: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Do not rerun a submergence whose folder (OUT/h_<H>, three decimals) holds a
        /// finished run: measure its snapshots over [steady_from, end_time] instead.
        #[arg(long)]
        reuse: bool,
    },
    /// Analyse the wave train of a finished wave-train run again over a time window, from its
    /// VTK snapshots and forces.csv: writes free_surface.csv, free_surface.png, waves.csv,
    /// and current.csv and current.png (the mean current under the train).
    Waves {
        /// The case file the run used.
        case: PathBuf,
        /// The run's output folder (holding particles.pvd and forces.csv).
        run: PathBuf,
        /// Start of the window, s (default: the case's steady_from).
        #[arg(long)]
        from: Option<f64>,
        /// End of the window, s (default: the case's end_time).
        #[arg(long)]
        to: Option<f64>,
        /// Output folder (default: RUN/waves_<from>_<to>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The overrides the run used, FIELD=VALUE (repeatable).
        #[arg(long = "set", value_name = "FIELD=VALUE")]
        sets: Vec<String>,
    },
    /// Print the split-stencil table of docs/refinement.md (every kernel and pattern): the
    /// published checks and the stencil a refined run uses, for one h/dp.
    Stencils {
        /// Smoothing length over particle spacing.
        #[arg(long, default_value_t = 1.5)]
        h_over_dp: f64,
    },
    /// Measure the gap ratio G and t_eff / t around the bodies of a finished 2D or 3D run from its
    /// VTK snapshots (the artefact measure, in flow); writes body_gap.csv into the run folder.
    Gaps {
        #[command(flatten)]
        run: FinishedRun,
    },
    /// The wave profile along the first body from a finished run's hull-side gauges (those
    /// with beside_walls), eta g / U^2 against 2x/L, beside a measured profile with the RMS
    /// difference (hull_profile.csv, hull_profile.png in the run's folder).
    Profile {
        #[command(flatten)]
        run: FinishedRun,
        /// The measured profile: a CSV whose first two columns are 2x/L and eta g / U^2.
        #[arg(long)]
        reference: Option<PathBuf>,
        /// The speed U of eta g / U^2, m/s (default as for `surface`).
        #[arg(long)]
        speed: Option<f64>,
    },
    /// The free surface of a finished 3D run seen from above: the time-mean elevation over a
    /// grid (surface.csv, surface.png) and the cusp line of the first body's waves against
    /// Kelvin's 19.47 degrees (cusp.csv), written into the run's folder.
    Surface {
        #[command(flatten)]
        run: FinishedRun,
        /// Node spacing of the map, m (default the case's dp).
        #[arg(long)]
        spacing: Option<f64>,
        /// The speed U of eta g / U^2, m/s (default the case's force-coefficient speed, else
        /// its inlet's).
        #[arg(long)]
        speed: Option<f64>,
        /// First cusp station behind the bow, m (default half the body's length).
        #[arg(long)]
        cusp_from: Option<f64>,
        /// Last cusp station behind the bow, m (default the end of the map).
        #[arg(long)]
        cusp_to: Option<f64>,
        /// Lateral clearance of the cusp search from the track, m (default the body's half
        /// breadth and 3 dp).
        #[arg(long)]
        clearance: Option<f64>,
    },
}

/// A finished run and the window of time a command reads of it (`gaps`, `profile`,
/// `surface`).
#[derive(clap::Args)]
struct FinishedRun {
    /// The case file the run used.
    case: PathBuf,
    /// The run's output folder (holding particles.pvd, gauges.csv).
    run: PathBuf,
    /// Start of the window, s: the snapshots at or after it (`gaps`, `surface`), the rows of
    /// gauges.csv after it (`profile`).
    #[arg(long, default_value_t = 0.0)]
    from: f64,
    /// ... and its end, s, at or before which (default: to the end).
    #[arg(long)]
    to: Option<f64>,
    /// The overrides the run used, FIELD=VALUE (repeatable).
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    sets: Vec<String>,
}

impl FinishedRun {
    /// The case file with its overrides.
    fn load(&self) -> Result<sph_cases::case::Case, String> {
        load_case(&self.case, &self.sets)
    }

    /// The end of the window, s (infinite: to the end of the run).
    fn end(&self) -> f64 {
        self.to.unwrap_or(f64::INFINITY)
    }
}

fn load_case(case: &std::path::Path, sets: &[String]) -> Result<sph_cases::case::Case, String> {
    let sets =
        sets.iter().map(|s| parse_assignment(s)).collect::<Result<Vec<_>, _>>().map_err(|e| e.to_string())?;
    sph_cases::case::Case::from_file_with(case, &sets).map_err(|e| e.to_string())
}

fn sweep(
    case_path: PathBuf,
    submergences: Vec<f64>,
    out: PathBuf,
    sets: Vec<String>,
    quiet: bool,
    threads: Option<usize>,
    reuse: bool,
) -> Result<(), String> {
    set_threads(threads)?;
    let case = load_case(&case_path, &sets)?;
    let dir = case_path.parent().unwrap_or(std::path::Path::new("."));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    sph_cases::sweep::run_sweep(&case, dir, &submergences, &out, !quiet, reuse).map_err(|e| e.to_string())?;
    let md = std::fs::read_to_string(out.join("sweep.md")).map_err(|e| e.to_string())?;
    say!("{md}");
    say!("written to {}", out.display());
    Ok(())
}

fn waves(
    case_path: PathBuf,
    run: PathBuf,
    from: Option<f64>,
    to: Option<f64>,
    out: Option<PathBuf>,
    sets: Vec<String>,
) -> Result<(), String> {
    use sph_cases::case::Validation;
    let case = load_case(&case_path, &sets)?;
    let Some(Validation::WaveTrain { steady_from, .. }) = case.validation else {
        return Err(format!(
            "validation of {}: not WaveTrain (allowed: a WaveTrain case)",
            case_path.display()
        ));
    };
    let (from, to) = (from.unwrap_or(steady_from), to.unwrap_or(case.end_time));
    let out = out.unwrap_or_else(|| run.join(format!("waves_{from}_{to}")));
    let (w, n) = sph_cases::sweep::reanalyse_waves(&case, &run, from, to, &out).map_err(|e| e.to_string())?;
    let heights: Vec<String> = w.train.heights.iter().take(3).map(|h| format!("{h:.5}")).collect();
    say!("{n} snapshots in [{from}, {to}] s");
    say!(
        "waves: wavelength {:.4} m from {} zero crossings (linear {:.4} m, {:+.2}%); heights [{}] m",
        w.train.wavelength,
        w.train.zero_crossings.len(),
        w.wavelength_linear,
        100.0 * (w.train.wavelength / w.wavelength_linear - 1.0),
        heights.join(", ")
    );
    say!(
        "lift {:.3} N/m (C_l {:.4}), drag {:.3} N/m; circulation {:.5} m^2/s; linear amplitude {:.5} m (point vortex at {:.3} m), {:.5} m (thin-airfoil load)",
        w.lift, w.lift_coefficient, w.drag, w.circulation, w.amplitude_point_vortex, w.depth, w.amplitude_thin_airfoil
    );
    say!("{}", current_line(&w));
    say!("written to {}", out.display());
    Ok(())
}

/// The current under a wave train and the wavelength that stands still in it, beside the
/// measured one.
fn current_line(w: &sph_analysis::wave_train::WaveReport) -> String {
    if !(w.current.is_finite() && w.wavelength_in_current.is_finite()) {
        return "current under the train: not measured (no wave train, or no velocity field)".to_string();
    }
    format!(
        "current under the train {:.4} m/s ({:+.2}% on the flow speed): a wave of the train's \
         amplitude stands still in it at {:.4} m; measured {:+.2}% from that",
        w.current,
        100.0 * (w.current / w.flow_speed - 1.0),
        w.wavelength_in_current,
        100.0 * (w.train.wavelength / w.wavelength_in_current - 1.0)
    )
}

fn gaps(r: FinishedRun) -> Result<(), String> {
    let (case, run, from) = (r.load()?, &r.run, r.from);
    let (g, n) = sph_cases::sweep::gaps_of_run(&case, run, from, r.end()).map_err(|e| e.to_string())?;
    let window = r.to.map_or(format!("t >= {from} s"), |to| format!("{from} s <= t <= {to} s"));
    let about = format!("boundary {}, {n} snapshots at {window}", case.boundary.as_str());
    let comment =
        format!("gap ratio per bin around the bodies in flow, {about}, made by: {}", command_line());
    let md =
        sph_cases::sweep::write_gaps(&g, &run.join("body_gap.csv"), &comment).map_err(|e| e.to_string())?;
    say!("{about}\n");
    say!("{md}");
    say!("written to {}", run.join("body_gap.csv").display());
    Ok(())
}

fn profile(r: FinishedRun, reference: Option<PathBuf>, speed: Option<f64>) -> Result<(), String> {
    let (case, run, window) = (r.load()?, &r.run, (r.from, r.end()));
    let p = sph_cases::hull_profile::hull_profile(&case, run, window, speed, reference.as_deref())
        .map_err(|e| e.to_string())?;
    let comment = format!(
        "the mean over t in ({}, {}] s of the hull-side gauges, made by: {}",
        window.0,
        window.1,
        command_line()
    );
    let summary =
        sph_cases::hull_profile::write_hull_profile(&p, run, &comment).map_err(|e| e.to_string())?;
    say!("{summary}");
    say!("written to {}", run.join("hull_profile.csv").display());
    Ok(())
}

fn surface(r: FinishedRun, options: sph_cases::surface::SurfaceOptions) -> Result<(), String> {
    let (case, run) = (r.load()?, &r.run);
    let options = sph_cases::surface::SurfaceOptions { from: r.from, to: r.end(), ..options };
    let report = sph_cases::surface::surface_of_run(&case, run, &options).map_err(|e| e.to_string())?;
    let comment =
        format!("time-mean free surface over {} snapshots, made by: {}", report.snapshots, command_line());
    let md = sph_cases::surface::write_surface(&report, run, &comment).map_err(|e| e.to_string())?;
    say!("{md}");
    say!("written to {}", run.join("surface.csv").display());
    Ok(())
}

/// This command line, for the provenance lines of the files it writes, with the program
/// path (e.g. `./target/release/sph-cases`) written as `sph-cases`.
fn command_line() -> String {
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    command.replacen(&std::env::args().next().unwrap_or_default(), "sph-cases", 1)
}

fn set_threads(threads: Option<usize>) -> Result<(), String> {
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| format!("cannot start {n} threads: {e}"))?;
    }
    Ok(())
}

fn artefact(
    paths: [PathBuf; 3],
    out: PathBuf,
    refine: f64,
    models: Vec<String>,
    threads: Option<usize>,
) -> Result<(), String> {
    use sph_cases::artefact;
    use sph_cases::case::{BoundaryName, Case};
    set_threads(threads)?;
    let models = if models.is_empty() {
        BoundaryName::ALL.to_vec()
    } else {
        models
            .iter()
            .map(|m| {
                BoundaryName::ALL.iter().copied().find(|b| b.as_str().eq_ignore_ascii_case(m)).ok_or_else(
                    || format!("invalid value for `--model`: {m} (allowed: Dynamic, Monaghan, Mdbc, Adami)"),
                )
            })
            .collect::<Result<Vec<_>, _>>()?
    };
    let load = |p: &PathBuf| {
        Case::from_file(p).and_then(|c| artefact::refined(&c, refine)).map_err(|e| e.to_string())
    };
    let cases = artefact::ArtefactCases {
        tank: load(&paths[0])?,
        bodies: load(&paths[1])?,
        channel: load(&paths[2])?,
    };
    let results = artefact::run_all(&cases, &models, true);
    artefact::write_report(&results, &cases, &out, &command_line()).map_err(|e| e.to_string())?;
    let md = std::fs::read_to_string(out.join("artefact.md")).map_err(|e| e.to_string())?;
    say!("{md}");
    say!("written to {}", out.display());
    Ok(())
}

/// The options of `sph-cases run` besides the case and its overrides.
struct RunArgs {
    out: Option<PathBuf>,
    end_time: Option<f64>,
    max_steps: Option<u64>,
    write_vtk: bool,
    progress: bool,
    threads: Option<usize>,
    checkpoint_every: Option<f64>,
}

/// A flag that SIGINT (Ctrl-C) and SIGTERM set: the run loop then writes a checkpoint at the
/// end of the current step, closes its files and stops. A second signal ends the program at
/// once (the newest checkpoint stays).
fn interrupt_flag() -> Result<Arc<AtomicBool>, String> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        // Registered first, so the second signal finds the flag set and exits.
        signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(&flag))
            .and_then(|_| signal_hook::flag::register(sig, Arc::clone(&flag)))
            .map_err(|e| format!("cannot install the handler of signal {sig}: {e}"))?;
    }
    Ok(flag)
}

/// The end of a run: its report, or the message of an interrupted run and exit status 130.
fn finish_run(
    r: Result<sph_cases::run::RunReport, CaseError>,
    out_dir: &std::path::Path,
) -> Result<(), String> {
    match r {
        Ok(r) => {
            print_report(&r);
            Ok(())
        }
        Err(e @ CaseError::Interrupted { .. }) => {
            eprintln!("{e}");
            std::process::exit(130);
        }
        Err(e) => Err(format!("{e}\noutput written so far is in {}", out_dir.display())),
    }
}

fn resume(
    run_dir: PathBuf,
    from: Option<PathBuf>,
    progress: bool,
    threads: Option<usize>,
) -> Result<(), String> {
    set_threads(threads)?;
    let ropts = ResumeOptions { progress, from, interrupt: Some(interrupt_flag()?), interrupt_at_step: None };
    #[cfg(feature = "mpi")]
    {
        use sph_parallel::Communicator;
        let world = sph_parallel::MpiWorld::init().map_err(|e| e.to_string())?;
        if world.size() > 1 {
            if ropts.from.is_some() {
                return Err("resume --from names one file; a run across processes resumes from the newest \
                            step every rank has a checkpoint of (leave --from out)"
                    .into());
            }
            let rank = world.rank();
            if rank == 0 {
                eprintln!("resuming {} on {} ranks", run_dir.display(), world.size());
            }
            let report = sph_cases::distributed::resume(&run_dir, &ropts, world);
            return finish_mpi(report, rank, &run_dir);
        }
    }
    eprintln!("resuming {}", run_dir.display());
    finish_run(sph_cases::run::resume(&run_dir, &ropts), &run_dir)
}

fn run(case: PathBuf, sets: Vec<String>, args: RunArgs) -> Result<(), String> {
    let sets =
        sets.iter().map(|s| parse_assignment(s)).collect::<Result<Vec<_>, _>>().map_err(|e| e.to_string())?;
    set_threads(args.threads)?;
    #[cfg(feature = "mpi")]
    {
        use sph_parallel::Communicator;
        let world = sph_parallel::MpiWorld::init().map_err(|e| e.to_string())?;
        if world.size() > 1 {
            return run_mpi(&case, &sets, args, world);
        }
    }
    let name = sph_cases::case::Case::from_file_with(&case, &sets).map_err(|e| e.to_string())?.name;
    let out_dir = args.out.unwrap_or_else(|| PathBuf::from("out").join(&name));
    let checkpoint = match args.checkpoint_every {
        None => CheckpointEvery::default(),
        Some(t) => CheckpointEvery::simulated(t).map_err(|e| e.to_string())?,
    };
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        progress: args.progress,
        max_steps: args.max_steps,
        end_time: args.end_time,
        write_vtk: args.write_vtk,
        checkpoint,
        interrupt: Some(interrupt_flag()?),
        interrupt_at_step: None,
    };
    eprintln!("case {} -> {}", case.display(), out_dir.display());
    finish_run(run_file_with(&case, &sets, &opts), &out_dir)
}

/// A run across the processes of an MPI job: every rank runs its slab, rank 0 reports.
#[cfg(feature = "mpi")]
fn run_mpi(
    path: &std::path::Path,
    sets: &[(String, String)],
    args: RunArgs,
    world: sph_parallel::MpiWorld,
) -> Result<(), String> {
    use sph_parallel::Communicator;
    let rank = world.rank();
    let case = sph_cases::case::Case::from_file_with(path, sets).map_err(|e| e.to_string())?;
    let case_dir = path.parent().unwrap_or(std::path::Path::new("."));
    let out_dir = args.out.unwrap_or_else(|| PathBuf::from("out").join(&case.name));
    let mut opts = RunOptions::new(&out_dir);
    (opts.max_steps, opts.end_time, opts.write_vtk) = (args.max_steps, args.end_time, args.write_vtk);
    if rank == 0 {
        eprintln!("case {} -> {} on {} ranks", path.display(), out_dir.display(), world.size());
        let left_out = sph_cases::distributed::outputs_left_out(&case);
        if !left_out.is_empty() {
            eprintln!("not written across ranks yet: {}", left_out.join(", "));
        }
    }
    opts.interrupt = Some(interrupt_flag()?);
    opts.checkpoint = match args.checkpoint_every {
        None => CheckpointEvery::default(),
        Some(t) => CheckpointEvery::simulated(t).map_err(|e| e.to_string())?,
    };
    let report = match case.dimension {
        2 => sph_cases::distributed::run::<2, _>(&case, case_dir, &opts, world),
        _ => sph_cases::distributed::run::<3, _>(&case, case_dir, &opts, world),
    };
    finish_mpi(report, rank, &out_dir)
}

/// The end of a run across processes: rank 0's report, or the message of an interrupted run
/// and exit status 130, or the rank's error.
#[cfg(feature = "mpi")]
fn finish_mpi(
    report: Result<sph_cases::distributed::DistributedReport, CaseError>,
    rank: usize,
    out_dir: &std::path::Path,
) -> Result<(), String> {
    let report = match report {
        Ok(r) => r,
        Err(e @ CaseError::Interrupted { .. }) => {
            if rank == 0 {
                eprintln!("{e}");
            }
            std::process::exit(130);
        }
        Err(e) => return Err(format!("rank {rank}: {e}\noutput written so far is in {}", out_dir.display())),
    };
    if rank == 0 {
        say!(
            "ranks: {}, steps: {}, simulated {:.4} s in {:.2} s wall-clock; {} particles, halo {:.1}% of them, {} rebalances",
            report.ranks,
            report.steps,
            report.time,
            report.wall_seconds,
            report.particles,
            100.0 * report.halo_fraction,
            report.rebalances
        );
        print_findings(&report.findings);
    }
    Ok(())
}

/// The summary of a finished run: the models, the particles, the steps, the validation
/// metric and the throughput (the last line).
fn print_report(r: &sph_cases::run::RunReport) {
    say!("{}", r.description);
    // Bodies inside a refined region have walls at their own spacing and more layers.
    let refined: String = r
        .info
        .refined_body_walls
        .iter()
        .map(|(b, layers, s)| format!("; body {b}: {layers} layers of {s:.4e} m"))
        .collect();
    say!(
        "particles: {} fluid + {} wall ({} layers{refined}), h = {:.4e} m, c0 = {:.3} m/s, equivalent viscosity {:.3e} m^2/s",
        r.info.fluid, r.info.boundary, r.info.wall_layers, r.info.h, r.info.c0, r.info.nu_equivalent
    );
    if let Some((n, reach)) = r.info.images {
        say!("symmetry plane: {n} mirror images at the start, laid {reach:.4e} m past the plane (not counted above)");
    }
    say!("steps: {}, simulated {:.4} s in {:.2} s wall-clock", r.steps, r.time, r.wall_seconds);
    let (builds, followed) = r.neighbour_builds;
    say!("neighbour list: {builds} builds, {followed} removals followed without one (this process)");
    print_findings(&sph_cases::run::Findings {
        front: r.front.clone(),
        hydrostatic: r.hydrostatic.clone(),
        waves: r.waves.clone(),
    });
    say!("throughput: {:.3e} particle-steps/s", r.throughput);
}

/// The validation measures of a run (a line each).
fn print_findings(r: &sph_cases::run::Findings) {
    if let Some(f) = &r.front {
        say!(
            "front vs Martin & Moyce: mean relative error {:.2}% (max {:.2}%, {} points); \
             surge speed dZ/dT {:.3} (experiment {:.3})",
            100.0 * f.mean_relative,
            100.0 * f.max_relative,
            f.points,
            f.speed_simulated,
            f.speed_reference
        );
    }
    if let Some(bins) = &r.hydrostatic {
        let worst =
            bins.iter().map(|b| (b.p_mean - b.p_exact).abs() / b.p_exact.max(1e-300)).fold(0.0, f64::max);
        say!("hydrostatic pressure: worst bin relative error {:.2}%", 100.0 * worst);
    }
    if let Some(w) = &r.waves {
        let heights: Vec<f64> = w.train.heights.iter().take(3).map(|h| (h * 1e4).round() / 1e4).collect();
        say!(
            "waves: wavelength {:.4} m from {} zero crossings (linear {:.4} m, {:+.1}%); heights {:?} m",
            w.train.wavelength,
            w.train.zero_crossings.len(),
            w.wavelength_linear,
            100.0 * (w.train.wavelength / w.wavelength_linear - 1.0),
            heights
        );
        say!(
            "lift {:.3} N/m (C_l {:.3}), drag {:.3} N/m; circulation {:.5} m^2/s; \
             linear amplitude {:.4} m (point vortex at {:.3} m), {:.4} m (thin-airfoil load)",
            w.lift,
            w.lift_coefficient,
            w.drag,
            w.circulation,
            w.amplitude_point_vortex,
            w.depth,
            w.amplitude_thin_airfoil
        );
        say!("{}", current_line(w));
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let done = |r: Result<(), String>| match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    };
    match cli.command {
        Command::Sweep { case, submergences, out, sets, quiet, threads, reuse } => {
            done(sweep(case, submergences, out, sets, quiet, threads, reuse))
        }
        Command::Waves { case, run, from, to, out, sets } => done(waves(case, run, from, to, out, sets)),
        Command::Gaps { run } => done(gaps(run)),
        Command::Profile { run, reference, speed } => done(profile(run, reference, speed)),
        Command::Surface { run, spacing, speed, cusp_from, cusp_to, clearance } => {
            let options = sph_cases::surface::SurfaceOptions {
                spacing,
                speed,
                cusp_from,
                cusp_to,
                clearance,
                ..Default::default()
            };
            done(surface(run, options))
        }
        Command::Stencils { h_over_dp } => {
            if (0.5..=3.0).contains(&h_over_dp) {
                say!("{}", sph_cases::stencils::table(h_over_dp));
                done(Ok(()))
            } else {
                done(Err(format!(
                    "invalid value for `--h-over-dp`: {h_over_dp} (allowed: a number in [0.5, 3])"
                )))
            }
        }
        Command::Artefact { tank, bodies, channel, out, refine, models, threads } => {
            done(artefact([tank, bodies, channel], out, refine, models, threads))
        }
        Command::Run { case, out, end_time, max_steps, no_vtk, quiet, threads, sets, checkpoint_every } => {
            let opts = RunArgs {
                out,
                end_time,
                max_steps,
                write_vtk: !no_vtk,
                progress: !quiet,
                threads,
                checkpoint_every,
            };
            done(run(case, sets, opts))
        }
        Command::Resume { run_dir, from, quiet, threads } => done(resume(run_dir, from, !quiet, threads)),
    }
}
