#pragma once
/// @file mpi_session.hpp
/// MPI for `mpirun -np P cmkf campaign ...` (built only with -DCMKF_WITH_MPI=ON): the session
/// (MPI_Init_thread / MPI_Finalize) and the Transport the campaign engine uses. Only the main
/// thread calls MPI (MPI_THREAD_FUNNELED).
#include <memory>

#include "cmkf/montecarlo/campaign.hpp"

namespace cmkf::mc {

/// Whether this process was started by an MPI launcher (OpenMPI, MPICH/Hydra, PMIx).
bool launched_by_mpi();

class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  Transport& transport();
  /// Ends every rank (after an error on one rank that the others cannot learn about).
  [[noreturn]] void abort(int code);

 private:
  std::unique_ptr<Transport> transport_;
};

}  // namespace cmkf::mc
