#pragma once
// The records behind the golden files in formats/samples/. test_samples regenerates the files from
// these and compares bytes; MMM_WRITE_SAMPLES=1 rewrites them (after a deliberate format change).
#include <algorithm>

#include "formats/container.hpp"
#include "formats/packet.hpp"
#include "formats/records.hpp"
#include "frontier/environment_library.hpp"
#include "plan/mission.hpp"
#include "sfi/super_frontier_information.hpp"

namespace mmm::test {

inline formats::PolytopeRecord samplePolytope(std::uint32_t robot, std::uint32_t seq, const Vec3& origin) {
  formats::PolytopeRecord p;
  p.robot = robot;
  p.sequence = seq;
  p.stamp = 12.5 + seq;
  p.origin = origin;
  p.pattern.range = 4.0f;
  p.pattern.yaw = 0.0f;
  p.pattern.fov_h = 360.0f;
  p.pattern.fov_v = 30.0f;
  p.pattern.z_min = float(origin.z() - 0.9);
  p.pattern.z_max = float(origin.z() + 1.0);
  p.pattern.rings = 2;
  p.pattern.rays_h = 8;
  p.pattern.rays_v = 3;
  p.quantum = 0.01f;
  p.extra = {{0, 3}, {3, 6}};
  const auto offs = formats::sampleOffsets(p);
  for (std::size_t i = 0; i < offs.size(); ++i) {
    const bool hit = (i % 5) == 1;
    const double len = formats::maxRayLength(p, offs[i].normalized()) * (hit ? 0.6 : 1.0);
    p.range.push_back(std::uint16_t(std::floor(len / p.quantum)));
    p.obstacle.push_back(hit ? 1 : 0);
  }
  return p;
}

// The voxel grid the samples' rays stand for having been cast in (VGRD, ZPVC).
inline formats::VoxelFaces sampleVoxels() { return formats::VoxelFaces{Vec3(-5, -5, -0.5), 0.1, 0.2}; }

// A bounded library of two robots' polytopes, built as mmm-frontier builds one (its live frontiers
// after deletion included, and the voxel grid of its owner's map).
inline formats::LibraryFile sampleLibrary() {
  Box3 region;
  region.min = Vec3(-5, -5, 0);
  region.max = Vec3(15, 10, 3);
  frontier::EnvironmentLibrary lib(1, region);
  lib.add(samplePolytope(1, 0, Vec3(0, 0, 1)));
  lib.add(samplePolytope(2, 0, Vec3(3, 1, 1)));
  lib.setVoxels(sampleVoxels());
  return lib.toFile();
}

// The same library with its Super Frontier Information: clusters (default parameters), viewpoints
// in its own free space and super viewpoints, as mmm-cluster and mmm-viewpoint write them.
inline formats::LibraryFile sampleClusteredLibrary() {
  formats::LibraryFile f = sampleLibrary();
  sfi::updateClusters(f.sfi, f.frontiers, sfi::ClusteringOptions{});
  const formats::SfiRecords clusters = f.sfi;
  const auto lib = frontier::EnvironmentLibrary::fromFile(f, "library-sfi.mmm");
  f.sfi = clusters;
  sfi::updateViewpoints(f.sfi, sfi::LibraryFreeSpace(lib), sfi::ViewpointOptions{}, f.header.region.min.z(),
                        f.header.region.max.z(), sfi::viewingElevationLimit(lib));
  return f;
}

// The golden files: name -> bytes.
inline std::vector<std::pair<std::string, Bytes>> goldenSamples() {
  std::vector<std::pair<std::string, Bytes>> out;
  // As mmm-star writes it: with its map's voxel grid (VGRD).
  out.emplace_back("polytope.mmm", formats::writePolytopeFile(samplePolytope(1, 0, Vec3(0, 0, 1)), sampleVoxels()));
  out.emplace_back("library.mmm", formats::writeLibraryFile(sampleLibrary()));
  out.emplace_back("library-sfi.mmm", formats::writeLibraryFile(sampleClusteredLibrary()));
  {
    // A library with a chunk type this reader does not know: it must be skipped, not refused.
    const auto lib = sampleLibrary();
    formats::ContainerWriter w(formats::Kind::library, 7);
    w.add(formats::kLibraryHeaderChunk, formats::encodeLibraryHeader(lib.header));
    const std::string note = "a chunk from a later minor version";
    w.add(formats::chunkType("xNTE"), ByteSpan(reinterpret_cast<const std::uint8_t*>(note.data()), note.size()));
    w.add(formats::kVersionVectorChunk, formats::encodeVersionVector(lib.versions));
    w.add(formats::kPolytopeChunk, formats::encodePolytope(lib.polytopes[0]));
    out.emplace_back("library-unknown-chunk.mmm", w.finish());
  }
  {
    // What robot 1 sends a peer that holds robot 2's polytope already: its own, packed.
    const auto lib = sampleLibrary();
    formats::PacketFile p;
    p.sender = lib.header;
    p.recipient = 2;
    p.head = lib.versions;
    p.base = {{2, 1}};
    for (const auto& q : lib.polytopes)
      if (q.robot == 1) p.polytopes.push_back(q);
    out.emplace_back("packet.mmm", formats::writePacketFile(p));
    // The same, packed with the voxel grid of the map its rays were cast in (ZPVC).
    p.voxels = sampleVoxels();
    out.emplace_back("packet-voxels.mmm", formats::writePacketFile(p));
    // Its polytope with every range on a voxel boundary of that grid, as mmm-star's stopped rays are:
    // the groups go as crossing symbols (a seed for the packet fuzzer's crossing decoder).
    formats::PolytopeRecord& q = p.polytopes.front();
    for (std::uint32_t i = 0; i < q.range.size(); ++i) {
      const auto values = formats::crossingValues(q, *p.voxels, i);
      const auto at = std::lower_bound(values.begin(), values.end(), std::int64_t(q.range[i]));
      if (at != values.end()) q.range[i] = std::uint16_t(*at);
    }
    out.emplace_back("packet-crossings.mmm", formats::writePacketFile(p));
  }
  {
    // A mission for two robots: robot 1 visits one super viewpoint on its way, robot 2 goes straight.
    plan::MissionFile m;
    m.now = 10;
    m.extra_time = 5;
    m.meeting_position = Vec3(3, 1, 1);
    m.meeting_id = 4;
    m.strategy = 0;
    m.total = 9;
    m.makespan = 6;
    m.cost = 9;
    m.meeting_time = 21;
    m.routes.push_back({1, 1.0, 6.0, {{2, Vec3(1, 2, 1), 13.0, 0}}, {Vec3(0, 0, 1), Vec3(1, 2, 1), Vec3(3, 1, 1)}});
    m.routes.push_back({2, 0.5, 3.0, {}, {Vec3(2.5, 0, 1), Vec3(3, 1, 1)}});
    out.emplace_back("mission.mmm", plan::writeMissionFile(m));
    plan::RouteFile r;
    r.robot = 1;
    r.now = 12;
    r.deadline = 21;
    r.position = Vec3(0.5, 1, 1);
    r.meeting = m.meeting_position;
    r.time = 4.5;
    r.value = 2.25;
    r.visits = {{2, Vec3(1, 2, 1), 13.1, 2.25}};
    r.polyline = {r.position, Vec3(1, 2, 1), Vec3(3, 1, 1)};
    out.emplace_back("route.mmm", plan::writeRouteFile(r));
  }
  {
    Bytes s = formats::writePolytopeFile(samplePolytope(3, 0, Vec3(1, 2, 1)));
    const Bytes b = formats::writePolytopeFile(samplePolytope(3, 1, Vec3(2, 2, 1)));
    s.insert(s.end(), b.begin(), b.end());
    out.emplace_back("stream.mmm", s);
  }
  return out;
}

}  // namespace mmm::test
