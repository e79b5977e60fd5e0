#pragma once
// `mocap view DIR`: the browser viewer of a run's output, a live recording or a solve
// (view/capture_folder.h), served on loopback until interrupted.

#include <atomic>
#include <string>

namespace mocap::apps {

struct ViewArgs {
  std::string dir;
  std::string host = "127.0.0.1";  // another host only when asked, with a warning
  int port = 8080;                 // 0: any free port (printed)
  int64_t seconds = 0;             // stop after this long (0: until interrupted)
};

// Exit status as the rest of the command line: 0 ok, 2 bad input (not a capture folder, a port
// in use), 1 runtime failure (the page not installed).
int View(const ViewArgs& args, const std::atomic<bool>* stop);

// The warning for a server on a host other than loopback (empty for loopback).
std::string NonLoopbackWarning(const std::string& host);

}  // namespace mocap::apps
