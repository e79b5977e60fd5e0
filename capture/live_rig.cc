#include "capture/live_rig.h"

#include <fstream>
#include <set>

#include "core/error.h"
#include "core/yaml_util.h"

namespace mocap::capture {

LiveRig LoadLiveRig(const std::string& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.RequireKeys({"live_rig", "cameras"});
  LiveRig rig;
  if (root.Has("live_rig")) {
    const YamlNode r = root["live_rig"];
    r.RequireKeys({"fps", "acquisition_fps", "trigger", "pixel_format", "packet_size",
                   "socket_buffer_bytes", "exposure_us", "gain_db", "lost_after_s",
                   "reconnect_every_s", "end_after_s"});
    rig.fps = r.Get("fps", rig.fps);
    if (!(rig.fps > 0 && rig.fps <= 10000)) r["fps"].Fail("must be in (0, 10000] Hz");
    rig.acquisition_fps = r.Get("acquisition_fps", rig.acquisition_fps);
    if (r.Has("acquisition_fps") && !(rig.acquisition_fps > 0 && rig.acquisition_fps <= 10000)) {
      r["acquisition_fps"].Fail("must be in (0, 10000] Hz");
    }
    const std::string trigger = r.Get("trigger", "free_run");
    if (trigger == "free_run") {
      rig.trigger = TriggerMode::kFreeRun;
    } else if (trigger == "software") {
      rig.trigger = TriggerMode::kSoftware;
    } else if (trigger == "line1") {
      rig.trigger = TriggerMode::kLine1;
    } else {
      r["trigger"].Fail("'" + trigger + "' is not one of free_run, software, line1");
    }
    rig.pixel_format = r.Get("pixel_format", rig.pixel_format.c_str());
    if (rig.pixel_format != "Mono8")
      r["pixel_format"].Fail("only Mono8 is supported (the detector reads 8-bit images)");
    rig.packet_size = r.Get("packet_size", rig.packet_size);
    if (rig.packet_size < 576 || rig.packet_size > 65000)
      r["packet_size"].Fail("must be 576 to 65000 bytes");
    rig.socket_buffer_bytes = r.Get("socket_buffer_bytes", rig.socket_buffer_bytes);
    if (rig.socket_buffer_bytes < 65536)
      r["socket_buffer_bytes"].Fail("must be at least 65536 bytes");
    rig.exposure_us = r.Get("exposure_us", rig.exposure_us);
    rig.gain_db = r.Get("gain_db", rig.gain_db);
    rig.lost_after_s = r.Get("lost_after_s", rig.lost_after_s);
    if (!(rig.lost_after_s > 0)) r["lost_after_s"].Fail("must be > 0 s");
    rig.reconnect_every_s = r.Get("reconnect_every_s", rig.reconnect_every_s);
    if (!(rig.reconnect_every_s > 0)) r["reconnect_every_s"].Fail("must be > 0 s");
    rig.end_after_s = r.Get("end_after_s", rig.end_after_s);
    if (rig.end_after_s < 0) r["end_after_s"].Fail("must be >= 0 s (0: never)");
  }
  const YamlNode cameras = root["cameras"];
  std::set<std::string> names, addresses;
  for (const YamlNode& c : cameras.Elements()) {
    c.RequireKeys({"name", "address", "serial", "width", "height"});
    LiveCamera cam;
    cam.name = c["name"].AsString();
    cam.address = c.Get("address", "");
    cam.serial = c.Get("serial", "");
    cam.width = c.Get("width", 0);
    cam.height = c.Get("height", 0);
    if (cam.address.empty() == cam.serial.empty()) c.Fail("give exactly one of address and serial");
    if (cam.width < 0 || cam.height < 0 || cam.width > 16384 || cam.height > 16384)
      c.Fail("width and height must be 0 to 16384");
    if (!names.insert(cam.name).second) c["name"].Fail("camera '" + cam.name + "' is listed twice");
    const std::string where = cam.address.empty() ? "serial " + cam.serial : cam.address;
    if (!addresses.insert(where).second) c.Fail(where + " is listed twice");
    rig.cameras.push_back(cam);
  }
  if (rig.cameras.empty()) cameras.Fail("no cameras");
  return rig;
}

void SaveLiveRig(const LiveRig& rig, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw RuntimeFailure(path + ": cannot write the rig file");
  static const char* kTrigger[] = {"free_run", "software", "line1"};
  out << "# A live rig: the cameras in the rig's order (capture/live_rig.h documents every key).\n"
      << "live_rig:\n"
      << "  fps: " << rig.fps << "\n";
  if (rig.acquisition_fps > 0) out << "  acquisition_fps: " << rig.acquisition_fps << "\n";
  out << "  trigger: " << kTrigger[static_cast<int>(rig.trigger)] << "\n"
      << "  pixel_format: " << rig.pixel_format << "\n"
      << "  packet_size: " << rig.packet_size << "\n"
      << "  socket_buffer_bytes: " << rig.socket_buffer_bytes << "\n";
  if (rig.exposure_us >= 0) out << "  exposure_us: " << rig.exposure_us << "\n";
  if (rig.gain_db >= 0) out << "  gain_db: " << rig.gain_db << "\n";
  out << "  lost_after_s: " << rig.lost_after_s << "\n"
      << "  reconnect_every_s: " << rig.reconnect_every_s << "\n"
      << "  end_after_s: " << rig.end_after_s << "\n"
      << "cameras:\n";
  for (const LiveCamera& c : rig.cameras) {
    out << "  - {name: " << c.name << ", ";
    if (!c.address.empty()) {
      out << "address: " << c.address;
    } else {
      out << "serial: \"" << c.serial << "\"";
    }
    out << ", width: " << c.width << ", height: " << c.height << "}\n";
  }
  if (!out) throw RuntimeFailure(path + ": write failed");
}

}  // namespace mocap::capture
