#include "sim/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <dlfcn.h>

#include <cstring>
#include <mutex>
#include <vector>

#include "core/error.h"

namespace mocap::sim {
namespace {

constexpr unsigned kGlRenderer = 0x1F01;  // GL_RENDERER
constexpr unsigned kGlUnsignedByte = 0x1401;

using GetStringFn = const unsigned char* (*)(unsigned);

// The process may only ever load one of the two; remember which.
std::mutex g_backend_mutex;
GlBackend g_loaded = GlBackend::kAuto;

void* OpenGlobal(const char* const* names, std::string* tried) {
  for (const char* const* n = names; *n != nullptr; ++n) {
    if (void* h = dlopen(*n, RTLD_NOW | RTLD_GLOBAL)) return h;
    *tried += std::string(tried->empty() ? "" : ", ") + *n;
  }
  return nullptr;
}

template <typename Fn>
Fn Sym(void* lib, const char* name, const char* backend) {
  void* p = dlsym(lib, name);
  if (p == nullptr) throw RuntimeFailure(std::string(backend) + ": missing symbol " + name);
  return reinterpret_cast<Fn>(p);
}

std::string RendererString(GetStringFn get_string) {
  if (get_string == nullptr) return "unknown";
  const unsigned char* s = get_string(kGlRenderer);
  return s ? reinterpret_cast<const char*>(s) : "unknown";
}

class EglContext : public GlContext {
 public:
  EglContext() {
    const char* names[] = {"libEGL.so.1", "libEGL.so", nullptr};
    std::string tried;
    lib_ = OpenGlobal(names, &tried);
    if (lib_ == nullptr) throw RuntimeFailure("EGL: cannot load " + tried);
    auto get_proc = Sym<PFNEGLGETPROCADDRESSPROC>(lib_, "eglGetProcAddress", "EGL");
    auto initialize = Sym<PFNEGLINITIALIZEPROC>(lib_, "eglInitialize", "EGL");
    auto choose_config = Sym<PFNEGLCHOOSECONFIGPROC>(lib_, "eglChooseConfig", "EGL");
    auto bind_api = Sym<PFNEGLBINDAPIPROC>(lib_, "eglBindAPI", "EGL");
    auto create_context = Sym<PFNEGLCREATECONTEXTPROC>(lib_, "eglCreateContext", "EGL");
    auto make_current = Sym<PFNEGLMAKECURRENTPROC>(lib_, "eglMakeCurrent", "EGL");
    terminate_ = Sym<PFNEGLTERMINATEPROC>(lib_, "eglTerminate", "EGL");
    destroy_ = Sym<PFNEGLDESTROYCONTEXTPROC>(lib_, "eglDestroyContext", "EGL");
    auto platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(get_proc("eglGetPlatformDisplayEXT"));
    if (platform_display == nullptr) throw RuntimeFailure("EGL: no eglGetPlatformDisplayEXT");

    // Prefer a hardware device (a GPU through the EGL device platform), else Mesa surfaceless.
    auto query_devices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(get_proc("eglQueryDevicesEXT"));
    auto query_device_string =
        reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(get_proc("eglQueryDeviceStringEXT"));
    if (query_devices != nullptr && query_device_string != nullptr) {
      EGLDeviceEXT devices[16];
      EGLint count = 0;
      if (query_devices(16, devices, &count) == EGL_TRUE) {
        for (EGLint i = 0; i < count && display_ == EGL_NO_DISPLAY; ++i) {
          const char* ext = query_device_string(devices[i], EGL_EXTENSIONS);
          if (ext != nullptr && std::strstr(ext, "EGL_MESA_device_software") != nullptr) continue;
          EGLDisplay d = platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
          if (d != EGL_NO_DISPLAY && initialize(d, nullptr, nullptr) == EGL_TRUE) {
            display_ = d;
            kind_ = "EGL device";
          }
        }
      }
    }
    if (display_ == EGL_NO_DISPLAY) {
      display_ = platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
      if (display_ == EGL_NO_DISPLAY || initialize(display_, nullptr, nullptr) != EGL_TRUE) {
        throw RuntimeFailure("EGL: cannot initialize a surfaceless display");
      }
      kind_ = "EGL surfaceless";
    }
    const EGLint attribs[] = {EGL_SURFACE_TYPE,
                              EGL_PBUFFER_BIT,
                              EGL_RENDERABLE_TYPE,
                              EGL_OPENGL_BIT,
                              EGL_RED_SIZE,
                              8,
                              EGL_GREEN_SIZE,
                              8,
                              EGL_BLUE_SIZE,
                              8,
                              EGL_ALPHA_SIZE,
                              8,
                              EGL_DEPTH_SIZE,
                              24,
                              EGL_NONE};
    EGLConfig config;
    EGLint num = 0;
    if (choose_config(display_, attribs, &config, 1, &num) != EGL_TRUE || num < 1) {
      throw RuntimeFailure("EGL: no config with a pbuffer, OpenGL and a 24-bit depth buffer");
    }
    if (bind_api(EGL_OPENGL_API) != EGL_TRUE) throw RuntimeFailure("EGL: cannot bind OpenGL");
    context_ = create_context(display_, config, EGL_NO_CONTEXT, nullptr);
    if (context_ == EGL_NO_CONTEXT) throw RuntimeFailure("EGL: cannot create a context");
    if (make_current(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) != EGL_TRUE) {
      throw RuntimeFailure("EGL: cannot make the context current");
    }
    renderer_ = RendererString(reinterpret_cast<GetStringFn>(get_proc("glGetString")));
  }
  ~EglContext() override {
    if (context_ != EGL_NO_CONTEXT) destroy_(display_, context_);
    if (display_ != EGL_NO_DISPLAY) terminate_(display_);
    // The library stays loaded: MuJoCo's GL function pointers point into it.
  }
  GlBackend backend() const override { return GlBackend::kEgl; }
  std::string description() const override { return kind_ + ", renderer " + renderer_; }

 private:
  void* lib_ = nullptr;
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  PFNEGLTERMINATEPROC terminate_ = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroy_ = nullptr;
  std::string kind_, renderer_;
};

class OsmesaContext : public GlContext {
 public:
  OsmesaContext() : buffer_(4 * 4 * 4) {
    const char* names[] = {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so", nullptr};
    std::string tried;
    lib_ = OpenGlobal(names, &tried);
    if (lib_ == nullptr) throw RuntimeFailure("OSMesa: cannot load " + tried);
    using CreateFn = OSMesaContext (*)(GLenum, GLint, GLint, GLint, OSMesaContext);
    using MakeCurrentFn = GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei);
    auto create = Sym<CreateFn>(lib_, "OSMesaCreateContextExt", "OSMesa");
    auto make_current = Sym<MakeCurrentFn>(lib_, "OSMesaMakeCurrent", "OSMesa");
    destroy_ = Sym<void (*)(OSMesaContext)>(lib_, "OSMesaDestroyContext", "OSMesa");
    context_ = create(OSMESA_RGBA, 24, 8, 0, nullptr);
    if (context_ == nullptr) throw RuntimeFailure("OSMesa: cannot create a context");
    // A tiny default framebuffer: MuJoCo renders into its own offscreen buffer.
    if (!make_current(context_, buffer_.data(), kGlUnsignedByte, 4, 4)) {
      throw RuntimeFailure("OSMesa: cannot make the context current");
    }
    auto get_proc = Sym<void* (*)(const char*)>(lib_, "OSMesaGetProcAddress", "OSMesa");
    renderer_ = RendererString(reinterpret_cast<GetStringFn>(get_proc("glGetString")));
  }
  ~OsmesaContext() override {
    if (context_ != nullptr) destroy_(context_);
  }
  GlBackend backend() const override { return GlBackend::kOsmesa; }
  std::string description() const override { return "OSMesa, renderer " + renderer_; }

 private:
  void* lib_ = nullptr;
  OSMesaContext context_ = nullptr;
  void (*destroy_)(OSMesaContext) = nullptr;
  std::vector<unsigned char> buffer_;
  std::string renderer_;
};

}  // namespace

std::optional<GlBackend> GlBackendFromName(const std::string& name) {
  if (name == "auto") return GlBackend::kAuto;
  if (name == "egl") return GlBackend::kEgl;
  if (name == "osmesa") return GlBackend::kOsmesa;
  return std::nullopt;
}

std::string GlBackendName(GlBackend backend) {
  switch (backend) {
    case GlBackend::kAuto:
      return "auto";
    case GlBackend::kEgl:
      return "egl";
    case GlBackend::kOsmesa:
      return "osmesa";
  }
  return "unknown";
}

std::unique_ptr<GlContext> GlContext::Create(GlBackend requested) {
  std::lock_guard<std::mutex> lock(g_backend_mutex);
  if (g_loaded != GlBackend::kAuto && requested != GlBackend::kAuto && requested != g_loaded) {
    throw RuntimeFailure("GL: this process already uses " + GlBackendName(g_loaded) +
                         "; MuJoCo cannot switch to " + GlBackendName(requested) +
                         " in the same process");
  }
  if (requested == GlBackend::kAuto && g_loaded != GlBackend::kAuto) requested = g_loaded;
  std::unique_ptr<GlContext> ctx;
  if (requested == GlBackend::kOsmesa) {
    ctx = std::make_unique<OsmesaContext>();
  } else if (requested == GlBackend::kEgl) {
    ctx = std::make_unique<EglContext>();
  } else {
    try {
      ctx = std::make_unique<EglContext>();
    } catch (const RuntimeFailure& egl_error) {
      try {
        ctx = std::make_unique<OsmesaContext>();
      } catch (const RuntimeFailure& osmesa_error) {
        throw RuntimeFailure(std::string("no headless GL: ") + egl_error.what() + "; " +
                             osmesa_error.what());
      }
    }
  }
  g_loaded = ctx->backend();
  return ctx;
}

}  // namespace mocap::sim
