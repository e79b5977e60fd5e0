#pragma once
// Headless OpenGL for MuJoCo's renderer, chosen at run time.
//
// MuJoCo 2.2.2 finds GL through whichever *GetProcAddress is already in the process (EGL first,
// then OSMesa), so a process that has libEGL loaded cannot use OSMesa. Neither library is
// linked: the chosen one is dlopen'ed here, before mjr_makeContext. One backend per process.

#include <memory>
#include <optional>
#include <string>

namespace mocap::sim {

// Which GL to use. kAuto: an EGL GPU device if there is one, else EGL surfaceless (Mesa), else
// OSMesa.
enum class GlBackend { kAuto, kEgl, kOsmesa };

// "auto", "egl", "osmesa" <-> enum.
std::optional<GlBackend> GlBackendFromName(const std::string& name);
std::string GlBackendName(GlBackend backend);

// A current GL context on the calling thread. Throws RuntimeFailure naming the backend and the
// step that failed.
class GlContext {
 public:
  static std::unique_ptr<GlContext> Create(GlBackend requested);
  virtual ~GlContext() = default;
  // The backend actually in use (never kAuto).
  virtual GlBackend backend() const = 0;
  // For logs: e.g. "EGL surfaceless, renderer llvmpipe (LLVM 15.0.6, 256 bits)".
  virtual std::string description() const = 0;
};

}  // namespace mocap::sim
