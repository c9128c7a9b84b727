#pragma once
/// \file mpi.hpp
/// MPI ranks as a clrender::Cluster (cluster.hpp), in the optional library
/// clrender_mpi (target clrender::mpi, built where CMake finds MPI). A
/// SceneSession given one renders over the ranks (session.hpp): the
/// `clrender` command, a Python script and the viewer under `mpirun`.
/// No MPI header leaks out.
///
/// Waits are bounded by CLRENDER_MPI_TIMEOUT seconds (default 600): past
/// it, every rank ends (MPI_Abort) with one line naming what it waited for.
/// CLRENDER_MPI_FAULT=RANK:die or RANK:stall makes that rank exit, or stop
/// sending its rays, at the start of a frame (for the tests).

#include <clrender/cluster.hpp>
#include <functional>
#include <memory>
#include <string>

namespace clrender {

/// Whether this process was started by a launcher (OpenMPI's mpirun, or a
/// PMI one: MPICH, Slurm) with more than one rank.
bool launched_by_mpirun();

class MpiCluster final : public Cluster {
 public:
  /// MPI_Init_thread (MPI_THREAD_SERIALIZED: any one thread at a time may
  /// call, as the viewer's render thread does) unless MPI is running
  /// already; MPI_Finalize at destruction where this started it.
  /// `on_abort` hears "rank K: what failed" before a failure inside a frame
  /// ends every rank (a command prints it); none: the process-wide log
  /// callback (log.hpp) gets it.
  explicit MpiCluster(int* argc = nullptr, char*** argv = nullptr,
                      std::function<void(const std::string&)> on_abort = {});
  ~MpiCluster() override;
  MpiCluster(const MpiCluster&) = delete;
  MpiCluster& operator=(const MpiCluster&) = delete;

  int rank() const override;
  int size() const override;
  void agree(const std::function<void()>& phase) override;
  void broadcast(void* data, std::size_t bytes, int root) override;
  void wait_broadcast(void* data, std::size_t bytes, int root) override;
  void all_reduce(std::vector<double>& values, Reduction op) override;
  std::vector<double> gather(double value) override;
  void send_bytes(const void* data, std::size_t bytes, int to) override;
  void receive_bytes(void* data, std::size_t bytes, int from) override;
  RayTransport& rays() override;
  [[noreturn]] void abort(const std::string& message) override;
  void barrier() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace clrender
