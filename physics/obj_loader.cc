#include "spinner/physics/obj_loader.h"

#include <algorithm>
#include <stdexcept>

#include <tiny_obj_loader.h>

namespace spinner::physics {
namespace {

std::vector<TriangleMesh> Convert(const tinyobj::ObjReader& reader, const std::string& name,
                                  const ObjLoadOptions& options) {
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  const std::vector<tinyobj::material_t>& materials = reader.GetMaterials();
  const size_t num_vertices = attrib.vertices.size() / 3;
  std::vector<TriangleMesh> meshes;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    TriangleMesh mesh;
    mesh.name = shape.name.empty() ? name + "#" + std::to_string(meshes.size()) : shape.name;
    mesh.reflectivity = options.default_reflectivity;
    const auto& ids = shape.mesh.material_ids;
    if (!ids.empty() && ids[0] >= 0 && static_cast<size_t>(ids[0]) < materials.size()) {
      const tinyobj::real_t* kd = materials[static_cast<size_t>(ids[0])].diffuse;
      mesh.reflectivity = std::clamp(static_cast<float>((kd[0] + kd[1] + kd[2]) / 3.0), 0.0f, 1.0f);
    }
    // Remap the global vertex indices used by this shape to a compact local list.
    std::vector<int> local(num_vertices, -1);
    size_t offset = 0;
    for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
      const size_t n = shape.mesh.num_face_vertices[f];
      std::vector<int> face;
      for (size_t k = 0; k < n; ++k) {
        const int vi = shape.mesh.indices[offset + k].vertex_index;
        if (vi < 0 || static_cast<size_t>(vi) >= num_vertices) {
          throw std::runtime_error("LoadObjMeshes: " + name + ": shape '" + mesh.name + "' face " +
                                   std::to_string(f) + " refers to vertex " + std::to_string(vi) +
                                   ", which does not exist");
        }
        if (local[static_cast<size_t>(vi)] < 0) {
          const Eigen::Vector3d p(attrib.vertices[3 * static_cast<size_t>(vi)],
                                  attrib.vertices[3 * static_cast<size_t>(vi) + 1],
                                  attrib.vertices[3 * static_cast<size_t>(vi) + 2]);
          local[static_cast<size_t>(vi)] = mesh.num_vertices();
          mesh.vertices.push_back((options.X_WO * (options.scale * p)).cast<float>());
        }
        face.push_back(local[static_cast<size_t>(vi)]);
      }
      for (size_t k = 1; k + 1 < face.size(); ++k) mesh.triangles.emplace_back(face[0], face[k], face[k + 1]);
      offset += n;
    }
    if (!mesh.triangles.empty()) meshes.push_back(std::move(mesh));
  }
  if (meshes.empty()) throw std::runtime_error("LoadObjMeshes: " + name + " holds no triangles");
  return meshes;
}

}  // namespace

std::vector<TriangleMesh> LoadObjMeshes(const std::filesystem::path& file, const ObjLoadOptions& options) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = false;  // fanned here, so a face's vertex count is known
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!std::filesystem::exists(file)) {
    throw std::runtime_error("LoadObjMeshes: cannot read '" + file.string() + "': no such file");
  }
  if (!reader.ParseFromFile(file.string(), config)) {
    throw std::runtime_error("LoadObjMeshes: cannot parse '" + file.string() + "': " + reader.Error());
  }
  return Convert(reader, file.string(), options);
}

std::vector<TriangleMesh> ParseObjMeshes(const std::string& obj_text, const std::string& mtl_text,
                                         const std::string& name, const ObjLoadOptions& options) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = false;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(obj_text, mtl_text, config)) {
    throw std::runtime_error("LoadObjMeshes: cannot parse " + name + ": " + reader.Error());
  }
  return Convert(reader, name, options);
}

}  // namespace spinner::physics
