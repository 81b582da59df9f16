// SPDX-License-Identifier: MIT
// A sweep over MPI ranks (`mpirun -np N pilelab sweep ...`): rank 0 hands out cases one at a
// time to whichever rank asks (dynamic load balancing: tall columns cost 100x short ones) and
// runs cases itself on a worker thread; every rank writes its case files into the shared
// output folder; rank 0 rebuilds the results table when all ranks are done. MPI support is
// compiled only when CMake finds MPI (PILELAB_WITH_MPI); without it mpi_launched() still tells
// that the process was started by mpirun, so the caller can refuse clearly.
#pragma once

#include "calib/sweep.h"

namespace pilelab::calib {

/// True if this build has MPI support.
bool mpi_built();
/// True if the environment says an MPI launcher started this process with more than one rank
/// (OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_SIZE above 1).
bool mpi_launched();

struct MpiSweepResult {
    SweepSummary summary; ///< on rank 0: all ranks; elsewhere: this rank
    int rank = 0, size = 1;
};

/// Runs the sweep over the ranks (MPI_Init .. MPI_Finalize inside). `o.parallel` is the number
/// of cases each rank runs at once (rank 0 dispatches besides). Progress and case_done are
/// reported on rank 0 only, for the cases of all ranks. Throws std::runtime_error without MPI.
MpiSweepResult run_sweep_mpi(const std::vector<SweepCase>& cases, const SweepOptions& o);

} // namespace pilelab::calib
