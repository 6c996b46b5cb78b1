// mmm-merge: a meeting's merge (paper IV-A). Merges libraries and applies packets into one library,
// or, with --packet, writes what this robot sends a peer: the polytopes the peer lacks by its
// version vector, packed.
#include <charconv>
#include <chrono>
#include <filesystem>
#include <optional>

#include "core/huge_page_malloc.hpp"
#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/tool.hpp"
#include "formats/container.hpp"
#include "formats/packet.hpp"
#include "formats/records.hpp"
#include "freespace/cast_polytope.hpp"
#include "map/map_io.hpp"
#include "merge/library_merge.hpp"

namespace {

std::uint32_t parseId(const std::string& s, const std::string& item) {
  std::uint32_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size())
    throw mmm::UsageError("--for: '" + item + "': expected ROBOT:NEXT with two unsigned 32-bit integers");
  return v;
}

// "none", or robot:next pairs separated by commas ("0:12,1:5").
mmm::formats::VersionVector parseVersions(const std::string& text) {
  mmm::formats::VersionVector v;
  if (text == "none") return v;
  std::size_t at = 0;
  while (at <= text.size()) {
    const std::size_t end = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, end - at);
    const std::size_t colon = item.find(':');
    if (colon == std::string::npos) throw mmm::UsageError("--for: '" + item + "' is neither a library file nor ROBOT:NEXT");
    mmm::formats::VersionEntry e;
    e.robot = parseId(item.substr(0, colon), item);
    e.next_sequence = parseId(item.substr(colon + 1), item);
    if (!v.empty() && e.robot <= v.back().robot) throw mmm::UsageError("--for: robots must be given in increasing order");
    v.push_back(e);
    at = end + 1;
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  mmm::useHugePageMalloc(argv);  // its libraries grow: see core/huge_page_malloc.hpp
  mmm::Tool tool("mmm-merge", "Merge Environment Libraries and apply packets (a meeting, paper IV-A), or write the packet "
                              "for a peer (--packet).");
  std::vector<std::string> inputs;
  std::string output, peer;
  bool packet = false;
  std::optional<std::uint32_t> robot;
  std::string map_path;
  mmm::map::MapLoadOptions map_options;
  double margin = -1;
  int minor = mmm::formats::kMinor;
  auto& cli = tool.cli();
  cli.add_option("inputs", inputs,
                 "Libraries and packets; the first must be a library (the one packets apply to). With --packet: the "
                 "sending robot's library. - for stdin")
      ->required();
  cli.add_option("-o,--output", output, "Output library, or packet with --packet (may name an input; - for stdout)")->required();
  cli.add_flag("--packet", packet, "Write the packet for the peer named by --for instead of merging");
  cli.add_option("--for", peer, "With --packet: the peer's library file, or its version vector as ROBOT:NEXT[,ROBOT:NEXT...] "
                                "(NEXT: one past the highest sequence it holds from ROBOT) or none")
      ->type_name("PEER");
  cli.add_option("--robot", robot, "Owner robot id of the merged library (default: the first library's owner)");
  cli.add_option("--map", map_path, "With --packet: the map the sender's polytopes were cast in (mmm-star --map); its voxel grid "
                                    "lets the packet predict ranges from voxel faces and code them as voxel-boundary crossings (ZPVC: smaller, the same polytopes). "
                                    "Default: the grid the library names (VGRD, from mmm-star's files), else none (ZPLY)")
      ->type_name("MAP");
  cli.add_option("--resolution", map_options.resolution, "With --map: voxel size for point-cloud maps, metres (as mmm-star)")
      ->capture_default_str();
  cli.add_option("--margin", margin, "With --map: how far short of a voxel mmm-star stopped its rays, metres (as mmm-star; "
                                     "negative: two voxels)")
      ->capture_default_str();
  cli.add_option("--minor", minor, "With --packet: the format minor the peer reads: 4 (ZPLY, no voxel grid), 5 (ZPVX, 1.5's "
                                   "packing with the grid) or 6 (ZPVC)")
      ->capture_default_str();
  return tool.run(
      argc, argv,
      [&] {
        if (std::count(inputs.begin(), inputs.end(), "-") > 1) throw mmm::UsageError("stdin (-) can be read only once");
        if (packet && peer.empty()) throw mmm::UsageError("--packet needs --for PEER");
        if (!packet && !peer.empty()) throw mmm::UsageError("--for goes with --packet");
        if (packet && inputs.size() != 1) throw mmm::UsageError("--packet takes exactly one library, the sender's");
        if (packet && robot) throw mmm::UsageError("--robot goes with a merge, not with --packet");
        if (!map_path.empty() && !packet) throw mmm::UsageError("--map goes with --packet");
        if (map_path.empty() && (cli.count("--resolution") || cli.count("--margin"))) throw mmm::UsageError("--resolution and --margin go with --map");
        if (cli.count("--minor") && !packet) throw mmm::UsageError("--minor goes with --packet");
        if (minor < 4 || minor > mmm::formats::kMinor)
          throw mmm::UsageError("--minor must be 4, 5 or " + std::to_string(mmm::formats::kMinor) + " (1.3's ZPOL is read, not written)");
        mmm::map::checkLoadOptions(map_options);
        mmm::freespace::StarOptions cast;  // --margin is mmm-star's, checked as mmm-star checks it
        cast.margin = margin;
        mmm::freespace::validateOptions(cast);
      },
      [&] {
        auto t0 = std::chrono::steady_clock::now();
        std::vector<mmm::merge::NamedLibrary> libraries;
        std::vector<mmm::merge::NamedPacket> packets;
        std::size_t input_bytes = 0;
        for (const auto& in : inputs) {
          const std::string name = mmm::isStdio(in) ? "<stdin>" : in;
          const mmm::Bytes bytes = mmm::readInput(in);
          input_bytes += bytes.size();
          tool.addInput(name);
          for (const auto& c : mmm::formats::parseStream(bytes, name)) {
            if (c.kind == mmm::formats::Kind::library) {
              libraries.push_back({mmm::formats::readLibraryFile(c, name), name});
            } else if (c.kind == mmm::formats::Kind::packet && !packet) {
              if (libraries.empty()) throw mmm::UsageError(name + ": the first input must be a library (packets apply to it)");
              packets.push_back({mmm::formats::readPacketFile(c, name), name});
            } else {
              throw mmm::DataError(name, c.offset + 12, std::string("expected ") + (packet ? "a library" : "a library or a packet") +
                                                            ", found a " + mmm::formats::kindName(c.kind));
            }
          }
        }
        if (libraries.empty()) throw mmm::DataError(inputs.front(), "no library in the input");
        tool.setTiming("read", mmm::msSince(t0));
        t0 = std::chrono::steady_clock::now();

        if (packet) {
          if (libraries.size() != 1) throw mmm::DataError(inputs.front(), "--packet takes one library; the input holds " +
                                                                              std::to_string(libraries.size()));
          mmm::formats::VersionVector base;
          std::uint32_t recipient = mmm::formats::kNoId;
          if (std::filesystem::exists(peer)) {
            const auto p = mmm::formats::loadLibraryFile(peer);
            tool.addInput(peer);
            base = p.versions;
            recipient = p.header.owner;
          } else if (peer.find(':') != std::string::npos || peer == "none") {
            base = parseVersions(peer);
          } else {
            throw mmm::Error(mmm::ExitCode::no_input, "--for " + peer + ": no such library file (and not a version vector ROBOT:NEXT,...)");
          }
          auto p = mmm::merge::makePacket(libraries.front().file, base, recipient);
          if (!map_path.empty()) {
            const auto grid = mmm::map::loadMap(map_path, map_options);
            tool.addInput(map_path);
            p.voxels = mmm::freespace::voxelFacesOf(grid, margin);
          }
          // (Without --map, makePacket took the library's grid, VGRD, if it names one.) A 1.4 peer
          // reads no grid; a 1.5 peer reads ZPVX.
          if (minor == 4) p.voxels.reset();
          if (minor == 5 && p.voxels) p.layout = mmm::formats::kPackedVoxelPolytopesChunk;
          const mmm::Bytes bytes = mmm::formats::writePacketFile(p);
          mmm::writeOutput(output, bytes);
          tool.setTiming("packet", mmm::msSince(t0));
          tool.setCount("polytopes", p.polytopes.size());
          tool.setCount("bytes", bytes.size());
          tool.setCount("library_bytes", input_bytes);
          return;
        }

        mmm::merge::MergeOptions o;
        o.owner = robot;
        mmm::merge::MergeReport r;
        const auto merged = mmm::merge::mergeLibraries(libraries, packets, o, &r);
        tool.setTiming("merge", mmm::msSince(t0));
        for (const auto& name : r.ignored) tool.warn(name + ": the packet brings nothing this library lacks (a replay); ignored");
        t0 = std::chrono::steady_clock::now();
        mmm::writeOutput(output, mmm::formats::writeLibraryFile(merged));
        tool.setTiming("write", mmm::msSince(t0));
        tool.summary()["changed"] = r.changed;
        tool.setCount("libraries", libraries.size());
        tool.setCount("packets_applied", r.packets_applied);
        tool.setCount("packets_ignored", r.packets_ignored);
        tool.setCount("polytopes", r.polytopes);
        tool.setCount("polytopes_added", r.added);
        tool.setCount("duplicates", r.duplicates);
        tool.setCount("frontiers", r.frontiers);
        tool.setCount("clusters", merged.sfi.clusters.size());
        tool.setCount("viewpoints", merged.sfi.viewpoints.size());
        tool.setCount("super_viewpoints", merged.sfi.super_viewpoints.size());
      });
}
