//! The communicator: what a distributed run needs of its processes. Two collectives carry
//! everything: an all-to-all of byte blocks (migration, halos, gathers) and the reductions
//! built on it. Reductions combine the ranks' values in rank order, so every rank gets the same
//! bits whatever the transport.

use sph_core::Real;
use std::sync::mpsc::{channel, Receiver, Sender};

/// The processes of one run, seen from one of them (its rank).
pub trait Communicator: Send {
    /// This process's rank, 0 .. size.
    fn rank(&self) -> usize;
    /// The number of processes.
    fn size(&self) -> usize;
    /// Sends `send[r]` to rank `r` and returns what each rank sent to this one, indexed by the
    /// sender. `send` has one block per rank; this rank's own block comes back as it is.
    /// Every rank must call it, the same number of times.
    fn exchange(&mut self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>>;

    /// Every rank's `x`, by rank.
    fn all_gather(&mut self, x: &[Real]) -> Vec<Vec<Real>> {
        let block: Vec<u8> = x.iter().flat_map(|v| v.to_bits().to_le_bytes()).collect();
        let send = vec![block; self.size()];
        self.exchange(send)
            .into_iter()
            .map(|b| {
                b.chunks_exact(8)
                    .map(|c| Real::from_bits(u64::from_le_bytes(c.try_into().unwrap())))
                    .collect()
            })
            .collect()
    }

    /// The smallest `x` over the ranks.
    fn min(&mut self, x: Real) -> Real {
        self.all_gather(&[x]).iter().map(|v| v[0]).fold(Real::INFINITY, Real::min)
    }

    /// The element-wise sum of `x` over the ranks, added in rank order.
    fn sum(&mut self, x: &[Real]) -> Vec<Real> {
        let all = self.all_gather(x);
        (0..x.len()).map(|k| all.iter().fold(0.0, |s, v| s + v[k])).collect()
    }
}

/// A run in one process: rank 0 of 1.
#[derive(Debug, Clone, Copy, Default)]
pub struct SingleProcess;

impl Communicator for SingleProcess {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn exchange(&mut self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        send
    }
}

/// One rank of a group of threads in one process that talk through channels: the ranks of a
/// distributed run without MPI, for tests and for comparing a decomposition with the
/// undivided run on any machine.
#[derive(Debug)]
pub struct ThreadRank {
    rank: usize,
    to: Vec<Sender<Vec<u8>>>,
    from: Vec<Receiver<Vec<u8>>>,
}

impl ThreadRank {
    /// The `size` ranks of a group, rank 0 first; move each to its own thread.
    pub fn group(size: usize) -> Vec<ThreadRank> {
        // channel (s, d) carries what s sends to d; FIFO per pair keeps collectives in order.
        let mut to: Vec<Vec<Sender<Vec<u8>>>> = (0..size).map(|_| Vec::with_capacity(size)).collect();
        let mut from: Vec<Vec<Option<Receiver<Vec<u8>>>>> = (0..size).map(|_| Vec::new()).collect();
        for (s, row) in to.iter_mut().enumerate() {
            for _d in 0..size {
                let (tx, rx) = channel();
                row.push(tx);
                from[s].push(Some(rx));
            }
        }
        // from[s][d] is the receiving end of what s sends to d.
        (0..size)
            .zip(to)
            .map(|(rank, to)| ThreadRank {
                rank,
                to,
                from: (0..size).map(|s| from[s][rank].take().expect("each end once")).collect(),
            })
            .collect()
    }
}

impl Communicator for ThreadRank {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.to.len()
    }
    fn exchange(&mut self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(send.len(), self.size(), "one block per rank");
        let mut own = Vec::new();
        for (d, block) in send.into_iter().enumerate() {
            if d == self.rank {
                own = block;
            } else {
                // A peer that hung up has failed its run; the receive below reports it.
                let _ = self.to[d].send(block);
            }
        }
        (0..self.size())
            .map(|s| {
                if s == self.rank {
                    std::mem::take(&mut own)
                } else {
                    self.from[s]
                        .recv()
                        .unwrap_or_else(|_| panic!("rank {s} left the run before rank {}", self.rank))
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thread_group_exchanges_blocks_and_reduces_in_rank_order() {
        let ranks = ThreadRank::group(3);
        let results: Vec<_> = std::thread::scope(|s| {
            let handles: Vec<_> = ranks
                .into_iter()
                .map(|mut c| {
                    s.spawn(move || {
                        let r = c.rank();
                        let got = c.exchange((0..3).map(|d| vec![r as u8, d as u8]).collect());
                        let min = c.min(10.0 - r as Real);
                        let sum = c.sum(&[0.1 * r as Real, 1.0]);
                        (r, got, min, sum)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (r, got, min, sum) in results {
            for (s, block) in got.iter().enumerate() {
                assert_eq!(block, &vec![s as u8, r as u8], "rank {r} from {s}");
            }
            assert_eq!(min, 8.0);
            assert_eq!(sum[0].to_bits(), ((0.0 + 0.1) + 0.2f64).to_bits());
            assert_eq!(sum[1], 3.0);
        }
    }
}
