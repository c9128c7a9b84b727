#pragma once
// `mpirun -np N clrender [flags]`: sort-last rendering over N ranks
// (docs/scaling.md). Each rank holds one brick of sort_last_grid(dims, N)
// (or of --bricks, which must then have N bricks) with its ghost layer,
// read from the file with offset reads where the format allows it (else
// rank 0 reads the volume and sends every rank its box), and marches it;
// the rays' state travels from rank to rank in visibility order, piece by
// piece (include/clrender/sort_last.hpp), so the image is the one-rank
// image. Rank 0 writes it.
#include <clrender/image.hpp>
#include <clrender/scene.hpp>
#include <functional>
#include <string>

namespace clrender::cli {

/// MPI_Init when this process was started by mpirun with more than one
/// rank (OpenMPI's, or a PMI launcher's, environment), MPI_Finalize at
/// the end; otherwise nothing (the command renders alone, as without MPI).
/// Ranks other than 0 keep their standard error to themselves.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  bool active() const { return size_ > 1; }
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0, size_ = 1;
  std::streambuf* cerr_ = nullptr;  // rank > 0: the real one, restored at the end
};

/// Renders `scene` over the session's ranks and hands rank 0 the image
/// (the other ranks get none). `frames` > 0: also times that many frames
/// and prints one JSON line from rank 0. Every rank throws the same
/// exception when any rank fails before the march ("rank K: ..."); a rank
/// that fails during it prints its error and aborts every rank
/// (MPI_Abort). Waits are bounded by CLRENDER_MPI_TIMEOUT seconds (default
/// 600).
void render_distributed(const Scene& scene, MpiSession& session,
                        const std::function<void(const Image&)>& write_on_rank0);

}  // namespace clrender::cli
