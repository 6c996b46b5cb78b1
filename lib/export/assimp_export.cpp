// OBJ and glTF binary through assimp's exporter. Faces are grouped by colour into one mesh and
// material each, since OBJ and glTF carry colour per material, not per face.
#include <assimp/Exporter.hpp>
#include <assimp/scene.h>

#include <map>

#include "core/error.hpp"
#include "export/mesh_export.hpp"

namespace mmm::exporter {

AssimpOutput writeWithAssimp(const ExportMesh& m, const std::string& format, const std::string& mtl_name) {
  std::map<Rgb, std::vector<std::size_t>> groups;
  for (std::size_t f = 0; f < m.faces.size(); ++f) groups[m.face_colour[f]].push_back(f);
  aiScene* scene = new aiScene();  // owned by the exporter's copy below; deleted at the end
  scene->mRootNode = new aiNode();
  scene->mNumMeshes = unsigned(groups.size());
  scene->mMeshes = new aiMesh*[scene->mNumMeshes];
  scene->mNumMaterials = unsigned(groups.size());
  scene->mMaterials = new aiMaterial*[scene->mNumMaterials];
  scene->mRootNode->mNumMeshes = scene->mNumMeshes;
  scene->mRootNode->mMeshes = new unsigned[scene->mNumMeshes];
  unsigned k = 0;
  for (const auto& [rgb, faces] : groups) {
    auto* mat = new aiMaterial();
    const aiColor3D colour(rgb[0] / 255.f, rgb[1] / 255.f, rgb[2] / 255.f);
    mat->AddProperty(&colour, 1, AI_MATKEY_COLOR_DIFFUSE);
    const aiString name("mmm_" + std::to_string(rgb[0]) + "_" + std::to_string(rgb[1]) + "_" + std::to_string(rgb[2]));
    mat->AddProperty(&name, AI_MATKEY_NAME);
    scene->mMaterials[k] = mat;
    auto* mesh = new aiMesh();
    mesh->mMaterialIndex = k;
    mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    // Each mesh carries its own copy of the vertices it uses, three per face: simple and exact.
    mesh->mNumVertices = unsigned(faces.size() * 3);
    mesh->mVertices = new aiVector3D[mesh->mNumVertices];
    mesh->mNumFaces = unsigned(faces.size());
    mesh->mFaces = new aiFace[mesh->mNumFaces];
    for (std::size_t i = 0; i < faces.size(); ++i) {
      aiFace& face = mesh->mFaces[i];
      face.mNumIndices = 3;
      face.mIndices = new unsigned[3];
      for (int c = 0; c < 3; ++c) {
        const Vec3& v = m.vertices[m.faces[faces[i]][c]];
        mesh->mVertices[3 * i + c] = aiVector3D(float(v.x()), float(v.y()), float(v.z()));
        face.mIndices[c] = unsigned(3 * i + c);
      }
    }
    scene->mMeshes[k] = mesh;
    scene->mRootNode->mMeshes[k] = k;
    ++k;
  }
  Assimp::Exporter exporter;
  const char* id = format == "obj" ? "obj" : format == "glb" ? "glb2" : nullptr;
  if (!id) {
    delete scene;
    throw UsageError("unsupported export format '" + format + "'");
  }
  const aiExportDataBlob* blob = exporter.ExportToBlob(scene, id);
  delete scene;
  if (!blob) throw Error(ExitCode::software, std::string("assimp could not export: ") + exporter.GetErrorString());
  AssimpOutput out;
  out.main.assign(static_cast<const std::uint8_t*>(blob->data), static_cast<const std::uint8_t*>(blob->data) + blob->size);
  for (const aiExportDataBlob* b = blob->next; b; b = b->next)
    if (std::string(b->name.C_Str()) == "mtl")
      out.mtl.assign(static_cast<const std::uint8_t*>(b->data), static_cast<const std::uint8_t*>(b->data) + b->size);
  // assimp names the material library after its blob; point the OBJ at the file we write.
  if (format == "obj") {
    std::string text(out.main.begin(), out.main.end());
    const auto at = text.find("mtllib ");
    if (at != std::string::npos) {
      const auto end = text.find('\n', at);
      text.replace(at, end - at, "mtllib " + mtl_name);
      out.main.assign(text.begin(), text.end());
    }
  }
  return out;
}

}  // namespace mmm::exporter
