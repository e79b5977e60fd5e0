// Headless GL (sim/gl_context.h): backend names both ways, and a context made on this machine's
// GL (an EGL device or Mesa's surfaceless EGL, or OSMesa) that says which it is.

#include "sim/gl_context.h"

#include <gtest/gtest.h>

namespace mocap::sim {
namespace {

TEST(GlContext, BackendNamesReadBackAndUnknownOnesAreRefused) {
  for (const GlBackend b : {GlBackend::kAuto, GlBackend::kEgl, GlBackend::kOsmesa}) {
    const std::optional<GlBackend> back = GlBackendFromName(GlBackendName(b));
    ASSERT_TRUE(back.has_value()) << GlBackendName(b);
    EXPECT_EQ(*back, b);
  }
  for (const char* bad : {"", "EGL", "opengl", "osmesa "})
    EXPECT_FALSE(GlBackendFromName(bad)) << bad;
}

// The one context of this process (one GL backend per process): never kAuto once made, and
// described by its backend and renderer.
TEST(GlContext, AnAutomaticContextIsMadeAndNamesWhatItRunsOn) {
  const std::unique_ptr<GlContext> context = GlContext::Create(GlBackend::kAuto);
  ASSERT_NE(context, nullptr);
  EXPECT_NE(context->backend(), GlBackend::kAuto);
  const std::string description = context->description();
  EXPECT_FALSE(description.empty());
  EXPECT_NE(description.find(context->backend() == GlBackend::kEgl ? "EGL" : "OSMesa"),
            std::string::npos)
      << description;
}

}  // namespace
}  // namespace mocap::sim
