#include "core/yaml_util.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace mocap {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlNode, UnknownKeyNamesFileLineAndKey) {
  const YamlNode root = YamlNode::LoadString("rig:\n  cameras: 6\n  camras: 7\n", "s.yaml");
  const std::string msg = ErrorOf([&] { root["rig"].RequireKeys({"cameras"}); });
  EXPECT_NE(msg.find("s.yaml:3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("rig.camras"), std::string::npos) << msg;
}

TEST(YamlNode, BadValueNamesPath) {
  const YamlNode root = YamlNode::LoadString("a:\n  b: [1, x, 3]\n", "f.yaml");
  const std::string msg = ErrorOf([&] { root["a"]["b"].AsVector3(); });
  EXPECT_NE(msg.find("f.yaml:2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("a.b[1]"), std::string::npos) << msg;
}

TEST(YamlNode, MissingKeyAndSyntaxError) {
  const YamlNode root = YamlNode::LoadString("a: 1\n", "f.yaml");
  EXPECT_NE(ErrorOf([&] { root["b"]; }).find("missing required key 'b'"), std::string::npos);
  EXPECT_NE(ErrorOf([] { YamlNode::LoadString("a: [1, 2\n", "g.yaml"); }).find("g.yaml:"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { YamlNode::LoadFile("/nonexistent/x.yaml"); }).find("cannot open"),
            std::string::npos);
}

TEST(YamlNode, TypedGettersWithDefaults) {
  const YamlNode root = YamlNode::LoadString("x: 2.5\nn: 3\nflag: true\nv: [1, 2, 3]\n", "f");
  EXPECT_DOUBLE_EQ(root.Get("x", 0.0), 2.5);
  EXPECT_DOUBLE_EQ(root.Get("missing", 7.0), 7.0);
  EXPECT_EQ(root.Get("n", 0), 3);
  EXPECT_TRUE(root.Get("flag", false));
  EXPECT_EQ(root["v"].AsVector3(), Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(ErrorOf([&] { root["x"].AsInt(); }).empty());
}

}  // namespace
}  // namespace mocap
