//! The ranks of an MPI run (rsmpi on the system's MPI library): one process per rank, started
//! by `mpirun -n N`, on one machine or many.

use crate::comm::Communicator;
use crate::ParallelError;
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator as _, CommunicatorCollectives as _};
use mpi::Count;

/// MPI's world communicator, with the library initialised for the life of the value.
pub struct MpiWorld {
    world: SimpleCommunicator,
    // Finalises MPI when dropped, after the world.
    _universe: mpi::environment::Universe,
}

// SAFETY: the world is driven from one thread at a time (a distributed run keeps its
// communicator behind a mutex), and MPI is initialised with MPI_THREAD_SERIALIZED, which
// allows calls from any thread as long as no two are at once.
unsafe impl Send for MpiWorld {}

impl std::fmt::Debug for MpiWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MpiWorld(rank {} of {})", self.world.rank(), self.world.size())
    }
}

impl MpiWorld {
    /// Initialises MPI (once per process) and takes its world.
    pub fn init() -> Result<Self, ParallelError> {
        let (universe, provided) =
            mpi::initialize_with_threading(mpi::Threading::Serialized).ok_or_else(|| {
                ParallelError::Decomposition("MPI was already initialised in this process".into())
            })?;
        if provided < mpi::Threading::Serialized {
            return Err(ParallelError::Decomposition(format!(
                "the MPI library gives thread level {provided:?}; naval-sph needs Serialized or better"
            )));
        }
        abort_the_job_on_panic();
        Ok(Self { world: universe.world(), _universe: universe })
    }
}

/// A panic in one process of an MPI job would leave the others waiting for it in their next
/// collective forever (an unwinding process finalises MPI on its own); after the panic's
/// message, the hook aborts the whole job instead (`MPI_Abort` on the world, exit code 101).
fn abort_the_job_on_panic() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        report(info);
        eprintln!("a rank panicked: aborting the MPI job so the other ranks do not wait for it");
        SimpleCommunicator::world().abort(101);
    }));
}

impl Communicator for MpiWorld {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn exchange(&mut self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        let n = self.size();
        assert_eq!(send.len(), n, "one block per rank");
        let count = |b: &Vec<u8>| Count::try_from(b.len()).expect("a block under 2 GiB");
        let send_counts: Vec<Count> = send.iter().map(count).collect();
        let mut recv_counts = vec![0 as Count; n];
        self.world.all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let displs = |c: &[Count]| -> Vec<Count> {
            c.iter()
                .scan(0, |at, &k| {
                    let d = *at;
                    *at += k;
                    Some(d)
                })
                .collect()
        };
        let (send_displs, recv_displs) = (displs(&send_counts), displs(&recv_counts));
        // Neither buffer may be empty: an empty Vec<u8> points at address 1, which is Open
        // MPI's MPI_IN_PLACE, and an all-to-all refuses that as its receive buffer (a rank
        // that receives nothing: the gather to rank 0). One spare byte keeps a real address.
        let sent: usize = send.iter().map(Vec::len).sum();
        let mut flat: Vec<u8> = Vec::with_capacity(sent + 1);
        send.iter().for_each(|b| flat.extend_from_slice(b));
        flat.push(0);
        let total: usize = recv_counts.iter().map(|&c| c as usize).sum();
        let mut recv = vec![0u8; total + 1];
        {
            let sp = Partition::new(&flat[..sent], &send_counts[..], &send_displs[..]);
            let mut rp = PartitionMut::new(&mut recv[..total], &recv_counts[..], &recv_displs[..]);
            self.world.all_to_all_varcount_into(&sp, &mut rp);
        }
        (0..n)
            .map(|s| {
                let at = recv_displs[s] as usize;
                recv[at..at + recv_counts[s] as usize].to_vec()
            })
            .collect()
    }
}
