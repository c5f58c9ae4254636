#pragma once
/// @file
/// Wavefront OBJ meshes into a Scene (tinyobjloader, from Debian).
///
/// Each OBJ shape (`o`/`g` group) becomes one TriangleMesh named after it;
/// polygons are fanned into triangles. Its reflectivity is the mean of the
/// diffuse colour Kd of the shape's first material, or
/// `default_reflectivity` without one. Vertices are mapped to the world by
/// p_W = X_WO (scale * p_OBJ), for placing a model in a scene. Normals and
/// texture coordinates are ignored (the LiDAR uses geometric normals).

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "spinner/physics/scene.h"

namespace spinner::physics {

struct ObjLoadOptions {
  double scale = 1.0;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  float default_reflectivity = 0.2f;
};

/// Throws std::runtime_error naming the file (and tinyobjloader's message)
/// if it cannot be read or parsed, or holds no triangles.
std::vector<TriangleMesh> LoadObjMeshes(const std::filesystem::path& file, const ObjLoadOptions& options = {});

/// The same from OBJ text (and optional MTL text); `name` stands in for the
/// file name in messages.
std::vector<TriangleMesh> ParseObjMeshes(const std::string& obj_text, const std::string& mtl_text,
                                         const std::string& name, const ObjLoadOptions& options = {});

}  // namespace spinner::physics
