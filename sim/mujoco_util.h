#pragma once
// MuJoCo's default error handler writes MUJOCO_LOG.TXT, waits for Enter and exits; a test or a
// headless run must never do that. InstallMujocoHandlers() replaces both handlers: errors throw
// mocap::RuntimeFailure, warnings go to stderr once per message.

namespace mocap::sim {

// Idempotent; every sim entry point calls it before touching MuJoCo.
void InstallMujocoHandlers();

}  // namespace mocap::sim
