#include "live/controller_node.h"

// The C API only: OpenMPI's deprecated C++ bindings would need their own library.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "ik/figure.h"
#include "live/camera_node.h"

namespace mocap::live {

void RunControllerNode(const MarkerSet& markers, const std::string& out_dir) {
  const ik::Figure figure = ik::Figure::Reference(markers);
  std::filesystem::create_directories(out_dir);
  std::ofstream out(out_dir + "/controller_joints.csv");
  out << "frame";
  for (const std::string& name : figure.DofNames()) out << "," << name;
  out << ",residual_rms_mm\n";
  std::vector<double> msg(static_cast<size_t>(figure.num_dofs()) + 2);
  while (true) {
    MPI_Status status;
    MPI_Recv(msg.data(), static_cast<int>(msg.size()), MPI_DOUBLE, 0, MPI_ANY_TAG, MPI_COMM_WORLD,
             &status);
    if (status.MPI_TAG == kTagEnd) break;
    std::ostringstream row;
    row.precision(10);
    row << static_cast<int64_t>(msg[0]);
    for (size_t k = 1; k < msg.size(); ++k) row << "," << msg[k];
    out << row.str() << "\n" << std::flush;
  }
}

}  // namespace mocap::live
