// OBJ and glTF binary through assimp's exporter (mesh_export.hpp says how faces are grouped).
#include <assimp/Exporter.hpp>
#include <assimp/scene.h>

#include <map>

#include "core/error.hpp"
#include "export/mesh_export.hpp"

namespace mmm::exporter {

namespace {
// One mesh of `primitives` (faces or edges, by index into `m`), indexed over the distinct positions
// they use (as float32, what the file stores): two polytopes sampled from the same pose share
// vertices, and a reader joins identical positions anyway.
template <std::size_t N>
aiMesh* groupMesh(const ExportMesh& m, const std::vector<std::array<std::uint32_t, N>>& primitives,
                  const std::vector<std::size_t>& members, unsigned material) {
  using Key = std::array<float, 3>;
  auto keyOf = [&](std::uint32_t v) { return Key{float(m.vertices[v].x()), float(m.vertices[v].y()), float(m.vertices[v].z())}; };
  std::map<Key, unsigned> local;
  std::vector<Key> order;  // first use, so that the file follows the mesh's own order
  for (const std::size_t p : members)
    for (const auto v : primitives[p])
      if (local.emplace(keyOf(v), unsigned(order.size())).second) order.push_back(keyOf(v));
  auto* mesh = new aiMesh();
  mesh->mMaterialIndex = material;
  mesh->mPrimitiveTypes = N == 3 ? aiPrimitiveType_TRIANGLE : aiPrimitiveType_LINE;
  mesh->mNumVertices = unsigned(order.size());
  mesh->mVertices = new aiVector3D[mesh->mNumVertices];
  for (unsigned k = 0; k < order.size(); ++k) mesh->mVertices[k] = aiVector3D(order[k][0], order[k][1], order[k][2]);
  mesh->mNumFaces = unsigned(members.size());
  mesh->mFaces = new aiFace[mesh->mNumFaces];
  for (std::size_t i = 0; i < members.size(); ++i) {
    aiFace& face = mesh->mFaces[i];
    face.mNumIndices = unsigned(N);
    face.mIndices = new unsigned[N];
    for (std::size_t c = 0; c < N; ++c) face.mIndices[c] = local.at(keyOf(primitives[members[i]][c]));
  }
  return mesh;
}

aiMaterial* colourMaterial(const Rgb& rgb) {
  auto* mat = new aiMaterial();
  const aiColor3D colour(rgb[0] / 255.f, rgb[1] / 255.f, rgb[2] / 255.f);
  mat->AddProperty(&colour, 1, AI_MATKEY_COLOR_DIFFUSE);
  const aiString name("mmm_" + std::to_string(rgb[0]) + "_" + std::to_string(rgb[1]) + "_" + std::to_string(rgb[2]));
  mat->AddProperty(&name, AI_MATKEY_NAME);
  return mat;
}
}  // namespace

AssimpOutput writeWithAssimp(const ExportMesh& m, const std::string& format, const std::string& mtl_name) {
  std::map<Rgb, std::vector<std::size_t>> faces_of, edges_of;
  for (std::size_t f = 0; f < m.faces.size(); ++f) faces_of[m.face_colour[f]].push_back(f);
  for (std::size_t e = 0; e < m.edges.size(); ++e) edges_of[m.edge_colour[e]].push_back(e);
  AssimpOutput out;
  aiScene* scene = new aiScene();  // deleted at the end (it owns everything below)
  scene->mRootNode = new aiNode();
  scene->mNumMeshes = unsigned(faces_of.size() + edges_of.size());
  scene->mMeshes = new aiMesh*[scene->mNumMeshes];
  scene->mNumMaterials = scene->mNumMeshes;
  scene->mMaterials = new aiMaterial*[scene->mNumMaterials];
  scene->mRootNode->mNumMeshes = scene->mNumMeshes;
  scene->mRootNode->mMeshes = new unsigned[scene->mNumMeshes];
  unsigned k = 0;
  auto add = [&](aiMesh* mesh, const Rgb& rgb) {
    scene->mMaterials[k] = colourMaterial(rgb);
    scene->mMeshes[k] = mesh;
    scene->mRootNode->mMeshes[k] = k;
    out.vertices += mesh->mNumVertices;
    ++k;
  };
  for (const auto& [rgb, members] : faces_of) add(groupMesh(m, m.faces, members, k), rgb);
  for (const auto& [rgb, members] : edges_of) add(groupMesh(m, m.edges, members, k), rgb);
  out.triangles = m.faces.size();
  out.lines = m.edges.size();
  out.meshes = k;
  Assimp::Exporter exporter;
  const char* id = format == "obj" ? "obj" : format == "glb" ? "glb2" : nullptr;
  if (!id) {
    delete scene;
    throw UsageError("unsupported export format '" + format + "'");
  }
  const aiExportDataBlob* blob = exporter.ExportToBlob(scene, id);
  delete scene;
  if (!blob) throw Error(ExitCode::software, std::string("assimp could not export: ") + exporter.GetErrorString());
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
