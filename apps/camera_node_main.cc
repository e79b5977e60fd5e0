// mocap-camera: one camera computer of a `mocap live --mpi` session, for a rig whose camera
// computers should carry no more than they need (no twin, no tracker):
//   mpirun -np 1 mocap live --mpi --rig rig.yaml --calib calibration.yaml --out DIR
//          : -np 6 mocap-camera --rig rig.yaml   (one command line)
// Rank r (1..N) owns camera r - 1 of the rig file (or of a recording, with --replay).

#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>

#include "core/error.h"
#include "live/camera_node.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocap-camera: one camera rank of a mocap live --mpi session"};
  mocap::live::CameraNodeOptions o;
  app.add_option("--rig", o.rig, "the live rig file (this rank's camera through Aravis)");
  app.add_option("--replay", o.replay,
                 "a frame or blob recording (this rank's camera's part of it)");
  app.add_option("--frames", o.max_frames, "stop after this many frames")
      ->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  int status = 0;
  try {
    if (o.rig.empty() == o.replay.empty())
      throw mocap::InputError("give one of --rig (cameras) and --replay (a recording)");
    if (rank == 0)
      throw mocap::InputError("rank 0 is the server (mocap live --mpi); camera ranks are 1 .. N");
    o.camera = rank - 1;
    o.num_cameras = mocap::live::CameraCount(o);
    mocap::live::RunCameraNode(o, &g_stop);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap-camera: rank %d: %s\n", rank, e.what());
    status = dynamic_cast<const mocap::InputError*>(&e) ? 2 : 1;
    MPI_Abort(MPI_COMM_WORLD, status);
  }
  MPI_Finalize();
  return status;
}
