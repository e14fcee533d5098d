// Whether two section densities are the same bytes: for the tests of what must reproduce a
// build exactly (a cache file loaded back, the paper's arm read from its file).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>

#include "densik/density_function.h"
#include "densik/section_densities.h"

namespace densik::test {

/// Same box, bins, mirroring, scale and 16-bit codes.
inline void ExpectIdenticalFunctions(const DensityFunction& a, const DensityFunction& b) {
  EXPECT_EQ(a.min_ix(), b.min_ix());
  EXPECT_EQ(a.min_iy(), b.min_iy());
  EXPECT_EQ(a.size_x(), b.size_x());
  EXPECT_EQ(a.size_y(), b.size_y());
  EXPECT_EQ(a.mirrored(), b.mirrored());
  EXPECT_EQ(a.occupied_bins(), b.occupied_bins());
  EXPECT_EQ(a.scale(), b.scale());
  EXPECT_TRUE(std::ranges::equal(a.codes(), b.codes()));
}

/// Every section's function identical, and the same fingerprint and grid.
inline void ExpectIdenticalDensities(const SectionDensities& a, const SectionDensities& b) {
  ASSERT_EQ(a.num_modules(), b.num_modules());
  EXPECT_EQ(a.model_fingerprint(), b.model_fingerprint());
  EXPECT_EQ(a.spec().cell_size, b.spec().cell_size);
  EXPECT_EQ(a.spec().orientation_bins, b.spec().orientation_bins);
  for (int i = 0; i + 1 < a.num_modules(); ++i) {
    SCOPED_TRACE("after module " + std::to_string(i));
    ExpectIdenticalFunctions(a.AfterModule(i), b.AfterModule(i));
  }
}

}  // namespace densik::test
