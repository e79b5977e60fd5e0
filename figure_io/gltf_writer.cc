#include "figure_io/gltf_writer.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include "core/error.h"
#include "figure_io/figure_frames.h"

namespace mocap::figure_io {
namespace {

using Vec3f = Eigen::Vector3f;

// Triangles of one mesh before they go into the shared vertex and index blocks.
struct Shape {
  std::vector<Vec3f> vertices;
  std::vector<uint16_t> indices;  // into `vertices`

  void Triangle(size_t a, size_t b, size_t c) {
    for (const size_t i : {a, b, c}) indices.push_back(static_cast<uint16_t>(i));
  }
};

// An octahedral bone (Blender's look) from the origin to `tip`: a square ring a fifth of the
// way along, wound outward.
void AddBone(Shape& shape, const Eigen::Vector3d& tip) {
  const double length = tip.norm();
  if (length < 1e-6) return;  // a zero-length bone would be degenerate triangles
  const Eigen::Vector3d d = tip / length;
  Eigen::Index least;
  d.cwiseAbs().minCoeff(&least);
  const Eigen::Vector3d u = d.cross(Eigen::Vector3d::Unit(least)).normalized();
  const Eigen::Vector3d v = d.cross(u);
  const double width = std::clamp(0.1 * length, 0.005, 0.03);
  const size_t base = shape.vertices.size();
  shape.vertices.push_back(Vec3f::Zero());
  const Eigen::Vector3d ring[4] = {u, v, -u, -v};
  for (const Eigen::Vector3d& e : ring)
    shape.vertices.push_back((0.2 * tip + width * e).cast<float>());
  shape.vertices.push_back(tip.cast<float>());
  for (size_t i = 0; i < 4; ++i) {
    const size_t r0 = base + 1 + i, r1 = base + 1 + (i + 1) % 4;
    shape.Triangle(base, r1, r0);
    shape.Triangle(base + 5, r0, r1);
  }
}

Shape Octahedron(double radius) {
  Shape shape;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {1.0, -1.0})
      shape.vertices.push_back((sign * radius * Eigen::Vector3d::Unit(axis)).cast<float>());
  }
  // Vertex 2 * axis + (negative ? 1 : 0); a face per octant, wound outward: mirroring an odd
  // number of axes reverses the winding.
  for (int sx = 0; sx < 2; ++sx) {
    for (int sy = 0; sy < 2; ++sy) {
      for (int sz = 0; sz < 2; ++sz) {
        const size_t x = sx, y = 2 + sy, z = 4 + sz;
        if ((sx + sy + sz) % 2 == 0) {
          shape.Triangle(x, y, z);
        } else {
          shape.Triangle(x, z, y);
        }
      }
    }
  }
  return shape;
}

// Builds the model's one buffer, its views and accessors.
class BufferBuilder {
 public:
  explicit BufferBuilder(tinygltf::Model& model) : model_(model) { model_.buffers.emplace_back(); }

  // A view over `bytes` bytes appended at a 4-byte boundary.
  int View(const void* data, size_t bytes, int target = 0, int stride = 0) {
    std::vector<unsigned char>& bin = model_.buffers[0].data;
    bin.resize((bin.size() + 3) / 4 * 4, 0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = bin.size();
    view.byteLength = bytes;
    view.byteStride = static_cast<size_t>(stride);
    view.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    bin.insert(bin.end(), p, p + bytes);
    model_.bufferViews.push_back(view);
    return static_cast<int>(model_.bufferViews.size()) - 1;
  }

  int Accessor(int view, size_t byte_offset, int component_type, size_t count, int type,
               std::vector<double> min = {}, std::vector<double> max = {}) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.byteOffset = byte_offset;
    a.componentType = component_type;
    a.count = count;
    a.type = type;
    a.minValues = std::move(min);
    a.maxValues = std::move(max);
    model_.accessors.push_back(std::move(a));
    return static_cast<int>(model_.accessors.size()) - 1;
  }

  // The binary chunk is padded to 4 bytes; so is the buffer, so that byteLength says it.
  void Finish() {
    std::vector<unsigned char>& bin = model_.buffers[0].data;
    bin.resize((bin.size() + 3) / 4 * 4, 0);
  }

 private:
  tinygltf::Model& model_;
};

// Per-axis bounds of float vectors, as the validator compares them: the stored floats.
void Bounds(const Vec3f* v, size_t n, std::vector<double>& min, std::vector<double>& max) {
  min.assign(3, INFINITY);
  max.assign(3, -INFINITY);
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      min[k] = std::min(min[k], static_cast<double>(v[i][k]));
      max[k] = std::max(max[k], static_cast<double>(v[i][k]));
    }
  }
}

// The meshes: one per segment (its bones) and one octahedron shared by the markers. Returns
// the mesh index of each shape.
std::vector<int> AddMeshes(tinygltf::Model& model, BufferBuilder& buffer,
                           const std::vector<Shape>& shapes, const std::vector<std::string>& names,
                           const std::vector<int>& materials) {
  std::vector<Vec3f> vertices;
  std::vector<uint16_t> indices;
  for (const Shape& s : shapes) {
    vertices.insert(vertices.end(), s.vertices.begin(), s.vertices.end());
    indices.insert(indices.end(), s.indices.begin(), s.indices.end());
  }
  // One view per kind; several POSITION accessors share theirs, so it states its stride.
  const int vertex_view = buffer.View(vertices.data(), vertices.size() * sizeof(Vec3f),
                                      TINYGLTF_TARGET_ARRAY_BUFFER, sizeof(Vec3f));
  const int index_view = buffer.View(indices.data(), indices.size() * sizeof(uint16_t),
                                     TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  std::vector<int> mesh_of(shapes.size(), -1);
  size_t v0 = 0, i0 = 0;
  for (size_t k = 0; k < shapes.size(); ++k) {
    const Shape& s = shapes[k];
    if (!s.indices.empty()) {
      std::vector<double> min, max;
      Bounds(s.vertices.data(), s.vertices.size(), min, max);
      tinygltf::Primitive p;
      p.attributes["POSITION"] =
          buffer.Accessor(vertex_view, v0 * sizeof(Vec3f), TINYGLTF_COMPONENT_TYPE_FLOAT,
                          s.vertices.size(), TINYGLTF_TYPE_VEC3, min, max);
      p.indices =
          buffer.Accessor(index_view, i0 * sizeof(uint16_t), TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                          s.indices.size(), TINYGLTF_TYPE_SCALAR);
      p.material = materials[k];
      p.mode = TINYGLTF_MODE_TRIANGLES;
      tinygltf::Mesh mesh;
      mesh.name = names[k];
      mesh.primitives.push_back(std::move(p));
      model.meshes.push_back(std::move(mesh));
      mesh_of[k] = static_cast<int>(model.meshes.size()) - 1;
    }
    v0 += s.vertices.size();
    i0 += s.indices.size();
  }
  return mesh_of;
}

int AddMaterial(tinygltf::Model& model, const std::string& name, std::vector<double> colour) {
  tinygltf::Material m;
  m.name = name;
  m.pbrMetallicRoughness.baseColorFactor = std::move(colour);
  m.pbrMetallicRoughness.metallicFactor = 0.0;
  m.pbrMetallicRoughness.roughnessFactor = 0.7;
  m.doubleSided = true;
  model.materials.push_back(std::move(m));
  return static_cast<int>(model.materials.size()) - 1;
}

std::vector<double> Values(const Eigen::Vector3d& v) { return {v[0], v[1], v[2]}; }
std::vector<double> Values(const Eigen::Quaterniond& q) { return {q.x(), q.y(), q.z(), q.w()}; }

void CheckMarkers(const MarkerTracks& markers, size_t frames, const std::string& path) {
  if (markers.names.empty()) return;
  if (markers.frames.size() != frames) {
    throw InputError(path + ": markers have " + std::to_string(markers.frames.size()) +
                     " frames, the poses " + std::to_string(frames));
  }
  for (size_t f = 0; f < frames; ++f) {
    const auto& frame = markers.frames[f];
    if (frame.size() != markers.names.size()) {
      throw InputError(path + ": frame " + std::to_string(f) + ": " + std::to_string(frame.size()) +
                       " marker positions for " + std::to_string(markers.names.size()) + " names");
    }
    for (size_t m = 0; m < frame.size(); ++m) {
      if (frame[m].present && !frame[m].position.allFinite()) {
        throw InputError(path + ": frame " + std::to_string(f) + ": marker " + markers.names[m] +
                         ": position is not finite");
      }
    }
  }
}

void CheckBodies(const std::vector<BodyTrack>& bodies, size_t frames, const std::string& path) {
  for (const BodyTrack& b : bodies) {
    if (b.frames.size() != frames) {
      throw InputError(path + ": body '" + b.name + "' has " + std::to_string(b.frames.size()) +
                       " frames, the poses " + std::to_string(frames));
    }
    for (size_t f = 0; f < frames; ++f) {
      const BodySample& s = b.frames[f];
      if (s.placed && (!s.position.allFinite() || !s.rotation.coeffs().allFinite() ||
                       !(s.rotation.norm() > 0))) {
        throw InputError(path + ": frame " + std::to_string(f) + ": body '" + b.name +
                         "': pose is not finite");
      }
    }
    for (const Eigen::Vector3d& m : b.markers) {
      if (!m.allFinite())
        throw InputError(path + ": body '" + b.name + "': a marker is not finite");
    }
  }
}

// A body's pose in every frame, in the file's axes, and whether it is ever not placed: frames
// not placed hold the last placed pose (before the first: the first placed one), neighbouring
// rotations in one hemisphere.
struct BodyPath {
  std::vector<Vec3f> positions;
  std::vector<Eigen::Quaterniond> rotations;
  bool ever_unplaced = false;
};
BodyPath PathOf(const BodyTrack& body) {
  const size_t n = body.frames.size();
  BodyPath path;
  path.positions.assign(n, Vec3f::Zero());
  path.rotations.assign(n, Eigen::Quaterniond::Identity());
  int first = -1;
  for (size_t f = 0; f < n; ++f) {
    const BodySample& s = body.frames[f];
    if (!s.placed) {
      path.ever_unplaced = true;
      if (f > 0) {
        path.positions[f] = path.positions[f - 1];
        path.rotations[f] = path.rotations[f - 1];
      }
      continue;
    }
    path.positions[f] = ToFile(s.position).cast<float>();
    Eigen::Quaterniond q = ToFile(s.rotation.normalized());
    if (f > 0 && q.dot(path.rotations[f - 1]) < 0) q.coeffs() = -q.coeffs();
    path.rotations[f] = q;
    if (first < 0) first = static_cast<int>(f);
  }
  for (int f = 0; f < first; ++f) {
    path.positions[f] = path.positions[first];
    path.rotations[f] = path.rotations[first];
  }
  return path;
}

// Every frame's position of marker m in the file's axes, and whether it is ever hidden:
// hidden frames hold the last seen position (before the first: the first seen one).
std::vector<Vec3f> MarkerPath(const MarkerTracks& markers, size_t m, bool* ever_hidden) {
  const size_t n = markers.frames.size();
  std::vector<Vec3f> path(n, Vec3f::Zero());
  *ever_hidden = false;
  int first = -1;
  for (size_t f = 0; f < n; ++f) {
    const MarkerSample& s = markers.frames[f][m];
    if (!s.present) *ever_hidden = true;
    if (s.present) {
      path[f] = ToFile(s.position).cast<float>();
      if (first < 0) first = static_cast<int>(f);
    } else if (f > 0) {
      path[f] = path[f - 1];
    }
  }
  for (int f = 0; f < first; ++f) path[f] = path[first];
  return path;
}

// Meshes: each figure's segments' bones in their own frames (file axes), figure after figure,
// then the marker octahedron (with markers), then each body's bones from its origin to its
// markers. Returns each one's mesh index.
std::vector<int> AddFigureMeshes(tinygltf::Model& model, BufferBuilder& buffer,
                                 const std::vector<const ik::Figure*>& figures,
                                 const std::vector<std::string>& prefixes, bool with_markers,
                                 double marker_radius_m, const std::vector<BodyTrack>& bodies) {
  const int figure_material = AddMaterial(model, "figure", {0.75, 0.75, 0.78, 1.0});
  const int marker_material =
      with_markers ? AddMaterial(model, "marker", {1.0, 0.55, 0.1, 1.0}) : -1;
  std::vector<Shape> shapes;
  std::vector<std::string> shape_names;
  std::vector<int> shape_materials;
  for (size_t k = 0; k < figures.size(); ++k) {
    const ik::Figure& figure = *figures[k];
    const auto children = Children(figure);
    for (size_t s = 0; s < figure.segments.size(); ++s) {
      Shape& shape = shapes.emplace_back();
      shape_names.push_back(prefixes[k] + figure.segments[s].name);
      shape_materials.push_back(figure_material);
      if (children[s].empty()) {
        AddBone(shape, ToFile(EndPoint(figure, static_cast<int>(s))));
      } else {
        for (const int c : children[s]) AddBone(shape, ToFile(figure.segments[c].offset));
      }
    }
  }
  if (with_markers) {
    shapes.push_back(Octahedron(marker_radius_m));
    shape_names.push_back("marker");
    shape_materials.push_back(marker_material);
  }
  const int body_material = bodies.empty() ? -1 : AddMaterial(model, "body", {0.2, 0.55, 1.0, 1.0});
  for (const BodyTrack& b : bodies) {
    Shape& shape = shapes.emplace_back();
    for (const Eigen::Vector3d& m : b.markers) AddBone(shape, ToFile(m));
    shape_names.push_back(b.name);
    shape_materials.push_back(body_material);
  }
  return AddMeshes(model, buffer, shapes, shape_names, shape_materials);
}

// The animation's samples, each kind to go in one buffer view.
struct AnimationSamples {
  std::vector<float> times;
  std::vector<Eigen::Quaterniond> first_rotation;  // each segment's, as written
  std::vector<float> rotations;     // segment after segment, then each body's, x y z w
  std::vector<Vec3f> translations;  // the roots', then each marker's, then each body's
  std::vector<Vec3f> scales;  // markers ever hidden, then bodies ever not placed: 1 shown, 0 not
  std::vector<bool> ever_hidden;  // per marker
  size_t hidden_markers = 0;      // scale blocks of the markers
  std::vector<BodyPath> bodies;
};

// Each figure's rotations (segment after segment, figure after figure) and roots' translations
// (figure after figure), then each marker's path, then each body's rotations and path.
AnimationSamples SampleAnimation(const std::vector<const ik::Figure*>& figures,
                                 const std::vector<std::vector<const ik::Pose*>>& shown,
                                 double rate_hz, const MarkerTracks& markers,
                                 const std::vector<BodyTrack>& bodies) {
  const size_t frames = shown[0].size(), num_markers = markers.names.size();
  AnimationSamples a;
  a.times.resize(frames);
  for (size_t f = 0; f < frames; ++f)
    a.times[f] = static_cast<float>(static_cast<double>(f) / rate_hz);
  for (size_t k = 0; k < figures.size(); ++k) {
    for (size_t s = 0; s < figures[k]->segments.size(); ++s) {
      Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
      for (size_t f = 0; f < frames; ++f) {
        Eigen::Quaterniond q = ToFile(shown[k][f]->rotation[s]);
        // q and -q are one rotation; keep neighbours in one hemisphere so interpolation between
        // them takes the short way in every reader.
        if (q.dot(previous) < 0) q.coeffs() = -q.coeffs();
        previous = q;
        if (f == 0) a.first_rotation.push_back(q);
        const Eigen::Vector4f c = q.coeffs().cast<float>().normalized();  // x y z w, glTF's order
        a.rotations.insert(a.rotations.end(), c.data(), c.data() + 4);
      }
    }
  }
  a.translations.reserve((figures.size() + num_markers) * frames);
  for (size_t k = 0; k < figures.size(); ++k)
    for (size_t f = 0; f < frames; ++f)
      a.translations.push_back(ToFile(shown[k][f]->root_position).cast<float>());
  a.ever_hidden.assign(num_markers, false);
  for (size_t m = 0; m < num_markers; ++m) {
    bool hidden = false;
    const std::vector<Vec3f> marker_path = MarkerPath(markers, m, &hidden);
    a.translations.insert(a.translations.end(), marker_path.begin(), marker_path.end());
    a.ever_hidden[m] = hidden;
    if (!hidden) continue;
    for (size_t f = 0; f < frames; ++f)
      a.scales.push_back(Vec3f::Constant(markers.frames[f][m].present ? 1.0f : 0.0f));
  }
  a.hidden_markers = a.scales.size() / std::max<size_t>(frames, 1);
  for (const BodyTrack& b : bodies) {
    BodyPath path = PathOf(b);
    for (const Eigen::Quaterniond& q : path.rotations) {
      const Eigen::Vector4f c = q.coeffs().cast<float>().normalized();
      a.rotations.insert(a.rotations.end(), c.data(), c.data() + 4);
    }
    a.translations.insert(a.translations.end(), path.positions.begin(), path.positions.end());
    if (path.ever_unplaced) {
      for (size_t f = 0; f < frames; ++f)
        a.scales.push_back(Vec3f::Constant(b.frames[f].placed ? 1.0f : 0.0f));
    }
    a.bodies.push_back(std::move(path));
  }
  return a;
}

// The animation's channels, each sampled at the shared times from a view of the buffer.
class ChannelBuilder {
 public:
  ChannelBuilder(BufferBuilder& buffer, int time_accessor, size_t frames)
      : buffer_(buffer), time_accessor_(time_accessor), frames_(frames) {
    animation_.name = "motion";
  }
  void Add(int node, const std::string& target, int view, size_t byte_offset, int type) {
    tinygltf::AnimationSampler sampler;
    sampler.input = time_accessor_;
    sampler.output =
        buffer_.Accessor(view, byte_offset, TINYGLTF_COMPONENT_TYPE_FLOAT, frames_, type);
    sampler.interpolation = "LINEAR";
    animation_.samplers.push_back(sampler);
    tinygltf::AnimationChannel c;
    c.sampler = static_cast<int>(animation_.samplers.size()) - 1;
    c.target_node = node;
    c.target_path = target;
    animation_.channels.push_back(c);
  }
  tinygltf::Animation Take() { return std::move(animation_); }

 private:
  BufferBuilder& buffer_;
  int time_accessor_;
  size_t frames_;
  tinygltf::Animation animation_;
};

// The buffer views of the samples.
struct SampleViews {
  int rotation = -1, translation = -1, scale = -1;
};

// Where a figure's nodes and samples start: its first node, segment (of all figures' segments,
// in the rotation samples) and root translation block.
struct FigureSlot {
  int first_node = 0;
  size_t first_segment = 0;
  size_t root_block = 0;
  std::string prefix;  // of its nodes' names
};

// Nodes: the figure's segment s is node first_node + s, rotating (the root also moving); the
// roots in the scene.
void AddSegmentNodes(const ik::Figure& figure, const FigureSlot& slot,
                     const std::vector<int>& mesh_of, const AnimationSamples& a,
                     const Eigen::Vector3d& root_at_0, const SampleViews& views,
                     tinygltf::Model* model, ChannelBuilder* channels, tinygltf::Scene* scene) {
  const size_t segments = figure.segments.size(), frames = a.times.size();
  const auto children = Children(figure);
  for (size_t s = 0; s < segments; ++s) {
    const ik::Segment& seg = figure.segments[s];
    tinygltf::Node node;
    node.name = slot.prefix + seg.name;
    for (const int c : children[s]) node.children.push_back(slot.first_node + c);
    node.mesh = mesh_of[slot.first_segment + s];
    node.rotation = Values(a.first_rotation[slot.first_segment + s]);
    const Eigen::Vector3d t = seg.parent < 0 ? ToFile(root_at_0) : ToFile(seg.offset);
    if (t.norm() > 0) node.translation = Values(t);
    model->nodes.push_back(std::move(node));
    const int n = slot.first_node + static_cast<int>(s);
    channels->Add(n, "rotation", views.rotation,
                  (slot.first_segment + s) * frames * 4 * sizeof(float), TINYGLTF_TYPE_VEC4);
    if (seg.parent < 0) {
      channels->Add(n, "translation", views.translation, slot.root_block * frames * sizeof(Vec3f),
                    TINYGLTF_TYPE_VEC3);
    }
  }
  for (size_t s = 0; s < segments; ++s) {
    if (figure.segments[s].parent < 0)
      scene->nodes.push_back(slot.first_node + static_cast<int>(s));
  }
}

// A "markers" node in the scene, with a moving child per marker (scaled to nothing while hidden).
void AddMarkerNodes(const MarkerTracks& markers, int mesh, size_t figures,
                    const AnimationSamples& a, const SampleViews& views, tinygltf::Model* model,
                    ChannelBuilder* channels, tinygltf::Scene* scene) {
  const size_t frames = a.times.size();
  const int group = static_cast<int>(model->nodes.size());
  model->nodes.emplace_back();
  model->nodes[group].name = "markers";
  scene->nodes.push_back(group);
  size_t hidden_index = 0;
  for (size_t m = 0; m < markers.names.size(); ++m) {
    const int n = static_cast<int>(model->nodes.size());
    model->nodes[group].children.push_back(n);
    tinygltf::Node node;
    node.name = markers.names[m];
    node.mesh = mesh;
    const Vec3f& t0 = a.translations[(figures + m) * frames];
    node.translation = {t0[0], t0[1], t0[2]};
    if (a.ever_hidden[m]) {
      const float s0 = a.scales[hidden_index * frames][0];
      node.scale = {s0, s0, s0};
    }
    model->nodes.push_back(std::move(node));
    channels->Add(n, "translation", views.translation, (figures + m) * frames * sizeof(Vec3f),
                  TINYGLTF_TYPE_VEC3);
    if (a.ever_hidden[m]) {
      channels->Add(n, "scale", views.scale, hidden_index++ * frames * sizeof(Vec3f),
                    TINYGLTF_TYPE_VEC3);
    }
  }
}

// Where the bodies' samples start: rotation, translation and scale blocks.
struct BodySlot {
  size_t first_rotation = 0, first_translation = 0, first_scale = 0;
  int first_mesh = 0;
};

// A "bodies" node in the scene, with a child per body posed as it (scaled to nothing while not
// placed).
void AddBodyNodes(const std::vector<BodyTrack>& bodies, const BodySlot& slot,
                  const std::vector<int>& mesh_of, const AnimationSamples& a,
                  const SampleViews& views, tinygltf::Model* model, ChannelBuilder* channels,
                  tinygltf::Scene* scene) {
  const size_t frames = a.times.size();
  const int group = static_cast<int>(model->nodes.size());
  model->nodes.emplace_back();
  model->nodes[group].name = "bodies";
  scene->nodes.push_back(group);
  size_t scale_block = slot.first_scale;
  for (size_t b = 0; b < bodies.size(); ++b) {
    const int n = static_cast<int>(model->nodes.size());
    model->nodes[group].children.push_back(n);
    const BodyPath& path = a.bodies[b];
    tinygltf::Node node;
    node.name = bodies[b].name;
    node.mesh = mesh_of[slot.first_mesh + b];
    node.translation = {path.positions[0][0], path.positions[0][1], path.positions[0][2]};
    node.rotation = Values(path.rotations[0]);
    if (path.ever_unplaced) {
      const float s0 = bodies[b].frames[0].placed ? 1.0f : 0.0f;
      node.scale = {s0, s0, s0};
    }
    model->nodes.push_back(std::move(node));
    channels->Add(n, "rotation", views.rotation,
                  (slot.first_rotation + b) * frames * 4 * sizeof(float), TINYGLTF_TYPE_VEC4);
    channels->Add(n, "translation", views.translation,
                  (slot.first_translation + b) * frames * sizeof(Vec3f), TINYGLTF_TYPE_VEC3);
    if (path.ever_unplaced)
      channels->Add(n, "scale", views.scale, scale_block++ * frames * sizeof(Vec3f),
                    TINYGLTF_TYPE_VEC3);
  }
}

void WriteModel(const std::string& path, tinygltf::Model& model) {
  std::ofstream file(path, std::ios::binary);
  if (!file) throw RuntimeFailure(path + ": cannot write glTF file");
  tinygltf::TinyGLTF writer;
  const bool ok = writer.WriteGltfSceneToStream(&model, file, false, true);
  file.flush();
  if (!ok || !file) throw RuntimeFailure(path + ": write failed");
}

}  // namespace

std::string GlbOptions::Validate() const {
  if (!(marker_radius_m > 0) || !std::isfinite(marker_radius_m)) {
    return "marker_radius_m must be positive, got " + std::to_string(marker_radius_m);
  }
  return "";
}

void WriteGlb(const std::string& path, const ik::Figure& figure, const std::vector<ik::Pose>& poses,
              double rate_hz, const MarkerTracks& markers, const GlbOptions& options) {
  WriteGlb(path, {FigureMotion{"", figure, poses}}, rate_hz, markers, {}, options);
}

void WriteGlb(const std::string& path, const std::vector<FigureMotion>& motions, double rate_hz,
              const MarkerTracks& markers, const std::vector<BodyTrack>& bodies,
              const GlbOptions& options) {
  if (const std::string e = options.Validate(); !e.empty()) throw InputError(path + ": " + e);
  if (motions.empty()) throw InputError(path + ": no figure to write");
  std::vector<const ik::Figure*> figures;
  std::vector<std::vector<const ik::Pose*>> shown;
  std::vector<std::string> prefixes;
  for (const FigureMotion& m : motions) {
    figures.push_back(&m.figure);
    shown.push_back(FramePoses(m.figure, m.poses, rate_hz, path));
    prefixes.push_back(motions.size() > 1 ? m.name + ":" : "");
    if (shown.back().size() != shown[0].size()) {
      throw InputError(path + ": figure '" + m.name + "' has " +
                       std::to_string(shown.back().size()) + " frames, '" + motions[0].name + "' " +
                       std::to_string(shown[0].size()));
    }
  }
  CheckMarkers(markers, shown[0].size(), path);
  CheckBodies(bodies, shown[0].size(), path);
  const size_t frames = shown[0].size();
  const bool with_markers = !markers.names.empty();

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "mocap figure_io";
  BufferBuilder buffer(model);
  const std::vector<int> mesh_of = AddFigureMeshes(model, buffer, figures, prefixes, with_markers,
                                                   options.marker_radius_m, bodies);
  const AnimationSamples a = SampleAnimation(figures, shown, rate_hz, markers, bodies);
  const int time_view = buffer.View(a.times.data(), a.times.size() * sizeof(float));
  const int time_accessor =
      buffer.Accessor(time_view, 0, TINYGLTF_COMPONENT_TYPE_FLOAT, frames, TINYGLTF_TYPE_SCALAR,
                      {a.times.front()}, {a.times.back()});
  SampleViews views;
  views.rotation = buffer.View(a.rotations.data(), a.rotations.size() * sizeof(float));
  views.translation = buffer.View(a.translations.data(), a.translations.size() * sizeof(Vec3f));
  views.scale =
      a.scales.empty() ? -1 : buffer.View(a.scales.data(), a.scales.size() * sizeof(Vec3f));
  buffer.Finish();

  ChannelBuilder channels(buffer, time_accessor, frames);
  tinygltf::Scene scene;
  scene.name = "figure";
  FigureSlot slot;
  for (size_t k = 0; k < figures.size(); ++k) {
    slot.prefix = prefixes[k];
    slot.root_block = k;
    AddSegmentNodes(*figures[k], slot, mesh_of, a, shown[k][0]->root_position, views, &model,
                    &channels, &scene);
    slot.first_node += static_cast<int>(figures[k]->segments.size());
    slot.first_segment += figures[k]->segments.size();
  }
  if (with_markers)
    AddMarkerNodes(markers, mesh_of[slot.first_segment], figures.size(), a, views, &model,
                   &channels, &scene);
  if (!bodies.empty()) {
    BodySlot body_slot;
    body_slot.first_rotation = slot.first_segment;
    body_slot.first_translation = figures.size() + markers.names.size();
    body_slot.first_scale = a.hidden_markers;
    body_slot.first_mesh = static_cast<int>(slot.first_segment) + (with_markers ? 1 : 0);
    AddBodyNodes(bodies, body_slot, mesh_of, a, views, &model, &channels, &scene);
  }
  model.scenes.push_back(std::move(scene));
  model.defaultScene = 0;
  model.animations.push_back(channels.Take());
  WriteModel(path, model);
}

}  // namespace mocap::figure_io
