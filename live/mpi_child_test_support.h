#pragma once
// A test body that needs an MPI world, run in a child process of its own: MPI starts once per
// process, and the child leaves with _exit (Open MPI's allocations at exit are not the unit's
// leaks; the sanitizer build would count them). The body runs in a singleton world (rank 0) and
// returns a text the parent gets back; a child that dies or hangs (60 s) reads as such.

// The C API only, as the units.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#include <sys/wait.h>
#include <unistd.h>

#include <functional>
#include <string>

namespace mocap::live {

inline std::string RunInMpiChild(const std::function<std::string()>& body) {
  int fds[2];
  if (pipe(fds) != 0) return "no pipe";
  const pid_t pid = fork();
  if (pid < 0) return "fork failed";
  if (pid == 0) {
    close(fds[0]);
    alarm(60);
    MPI_Init(nullptr, nullptr);
    const std::string out = body();
    MPI_Finalize();
    for (size_t done = 0; done < out.size();) {
      const ssize_t n = write(fds[1], out.data() + done, out.size() - done);
      if (n <= 0) break;
      done += static_cast<size_t>(n);
    }
    _exit(0);
  }
  close(fds[1]);
  std::string in;
  char buffer[4096];
  for (ssize_t n; (n = read(fds[0], buffer, sizeof buffer)) > 0;) in.append(buffer, n);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) return "the child died of signal " + std::to_string(WTERMSIG(status));
  return in;
}

}  // namespace mocap::live
