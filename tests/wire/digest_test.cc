// The map digest: the same id from a core grid and from its wire form, canonical in the cells
// and signed zero, and the hexadecimal form round-trips.
#include "densik/wire/digest.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "densik/wire/geometry.h"

namespace densik::wire {
namespace {

OccupancyGrid Grid(double origin_x, std::vector<uint8_t> cells, bool outside = false) {
  return OccupancyGrid(Eigen::Vector2d(origin_x, 1.5), 0.25, 3, 2, std::move(cells), outside);
}

TEST(WireDigest, CoreAndWireGridsHaveOneId) {
  const OccupancyGrid grid = Grid(-2.0, {0, 1, 0, 0, 1, 1});
  const std::string id = GridDigestHex(grid);
  EXPECT_EQ(id.size(), 64u);
  EXPECT_EQ(id, ToHex(GridDigest(grid)));
  EXPECT_EQ(id, GridDigestHex(ToWire(grid)));
}

TEST(WireDigest, CanonicalInCellsSignedZeroAndOutside) {
  EXPECT_EQ(GridDigestHex(Grid(0.0, {0, 1, 0, 0, 1, 1})),
            GridDigestHex(Grid(-0.0, {0, 7, 0, 0, 255, 1}, /*outside=*/true)));
  v1::OccupancyGrid wire = ToWire(Grid(0.0, {0, 1, 0, 0, 1, 1}));
  wire.set_cells(std::string("\0\x09\0\0\x02\x01", 6));
  EXPECT_EQ(GridDigestHex(wire), GridDigestHex(Grid(0.0, {0, 1, 0, 0, 1, 1})));
  EXPECT_NE(GridDigestHex(Grid(0.0, {0, 1, 0, 0, 1, 1})),
            GridDigestHex(Grid(0.0, {1, 1, 0, 0, 1, 1})));
}

TEST(WireDigest, DependsOnOriginAndResolution) {
  const OccupancyGrid a = Grid(-2.0, {0, 1, 0, 0, 1, 1});
  EXPECT_NE(GridDigest(a), GridDigest(Grid(-1.5, a.cells())));
  const OccupancyGrid finer(a.origin(), 0.125, a.width(), a.height(), a.cells());
  EXPECT_NE(GridDigest(a), GridDigest(finer));
}

TEST(WireDigest, YawCountsOnlyWhenNotZero) {
  const OccupancyGrid a = Grid(-2.0, {0, 1, 0, 0, 1, 1});
  const OccupancyGrid zero(a.origin(), a.resolution(), 3, 2, a.cells(), false, -0.0);
  const OccupancyGrid turned(a.origin(), a.resolution(), 3, 2, a.cells(), false, 0.5);
  EXPECT_EQ(GridDigest(a), GridDigest(zero));
  EXPECT_NE(GridDigest(a), GridDigest(turned));
  EXPECT_EQ(GridDigestHex(turned), GridDigestHex(ToWire(turned)));
  // The bytes of an unrotated grid are today's: tag, 3 doubles, 2 uint32, cells.
  EXPECT_EQ(CanonicalGridBytes(a).size(), 24u + 24u + 8u + 6u);
  EXPECT_EQ(CanonicalGridBytes(turned).size(), CanonicalGridBytes(a).size() + 8u);
}

TEST(WireDigest, KnownSha256AndHexRoundTrip) {
  const std::string abc = "abc";
  const Digest d = Sha256Of(std::span(reinterpret_cast<const uint8_t*>(abc.data()), abc.size()));
  const std::string hex = ToHex(d);
  EXPECT_EQ(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(ParseHexDigest(hex), d);
  EXPECT_FALSE(ParseHexDigest(hex.substr(1)).has_value());
  std::string upper = hex;
  upper[0] = 'B';
  EXPECT_FALSE(ParseHexDigest(upper).has_value());
  Sha256 incremental;
  incremental.Update(std::string_view("a"));
  incremental.Update(std::string_view("bc"));
  EXPECT_EQ(incremental.Final(), d);
}

}  // namespace
}  // namespace densik::wire
