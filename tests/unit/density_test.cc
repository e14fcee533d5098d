#include "densik/density.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "densik/manipulator.h"
#include "densik/module.h"
#include "densik/se2.h"
#include "test_geometry.h"

namespace densik {
namespace {

using test::kDegree;
using test::kPi;

constexpr int kBins = 60;
constexpr double kCell = 0.1;
constexpr double kBinWidth = 2.0 * kPi / kBins;
// Relative precision of a stored cell value: density_function.h stores 16-bit codes with 10
// mantissa bits, "a relative precision of 2^-11".
constexpr double kStorage = 0x1p-11;
// Pooling block edge in cells for the total-variation comparison: 5 cells = 0.5 length units.
constexpr int kPool = 5;

// A revolute module as the test describes it, independently of MakeRevoluteModule: state s
// turns by (s - (states - 1) / 2) * step, then moves `length` along the new x axis.
struct RevoluteSpec {
  int states;
  double step;
  double length;
  double Angle(int s) const { return (s - 0.5 * (states - 1)) * step; }
};

const RevoluteSpec kPaperSpec{5, 18 * kDegree, 1.0};
const RevoluteSpec kShortSpec{3, 24 * kDegree, 0.7};

std::vector<Module> ModulesOf(const std::vector<RevoluteSpec>& chain) {
  std::vector<Module> modules;
  for (const RevoluteSpec& m : chain) {
    modules.push_back(MakeRevoluteModule(m.states, m.step, m.length));
  }
  return modules;
}

std::vector<RevoluteSpec> PaperChain(int k) { return std::vector<RevoluteSpec>(k, kPaperSpec); }

// Alternating 5-state 18-degree unit modules and 3-state 24-degree modules of length 0.7,
// base first. Not identical, so the density is built by the general (prepend) convolution.
std::vector<RevoluteSpec> MixedChain(int k) {
  std::vector<RevoluteSpec> chain;
  for (int i = 0; i < k; ++i) chain.push_back(i % 2 == 0 ? kPaperSpec : kShortSpec);
  return chain;
}

// Nearest orientation bin: bin b is centred on -pi + b * 2pi / 60.
int NearestBin(double theta) {
  const long b = std::lround((std::remainder(theta, 2.0 * kPi) + kPi) / kBinWidth);
  return static_cast<int>(((b % kBins) + kBins) % kBins);
}

// Calls visit(x, y, theta) with the exact end pose of every configuration of the chain.
void ForEachConfiguration(const std::vector<RevoluteSpec>& chain,
                          const std::function<void(double, double, double)>& visit) {
  std::function<void(size_t, double, double, double)> recurse = [&](size_t depth, double x,
                                                                    double y, double theta) {
    if (depth == chain.size()) {
      visit(x, y, theta);
      return;
    }
    const RevoluteSpec& m = chain[depth];
    for (int s = 0; s < m.states; ++s) {
      const double t = theta + m.Angle(s);
      recurse(depth + 1, x + m.length * std::cos(t), y + m.length * std::sin(t), t);
    }
  };
  recurse(0, 0.0, 0.0, 0.0);
}

// Mass, first and second moments of the positions (in cell units) of one orientation bin.
struct Moments {
  double mass = 0, sx = 0, sy = 0, sxx = 0, syy = 0;
  void Add(double m, double x, double y) {
    mass += m;
    sx += m * x;
    sy += m * y;
    sxx += m * x * x;
    syy += m * y * y;
  }
};

// A dense (x, y, bin) histogram over the cells [-half, half]^2.
struct Histogram {
  int half = 0;
  std::vector<double> values;
  explicit Histogram(int h)
      : half(h), values(static_cast<size_t>(2 * h + 1) * (2 * h + 1) * kBins, 0.0) {}
  int width() const { return 2 * half + 1; }
  size_t Index(int ix, int iy, int bin) const {
    if (std::abs(ix) > half || std::abs(iy) > half) throw std::out_of_range("histogram box");
    return (static_cast<size_t>(bin) * width() + (iy + half)) * width() + (ix + half);
  }
  double& At(int ix, int iy, int bin) { return values[Index(ix, iy, bin)]; }
  double At(int ix, int iy, int bin) const { return values[Index(ix, iy, bin)]; }
};

// Pools a histogram into kPool x kPool blocks whose boundaries are shifted by (ox, oy) cells,
// normalized to a probability.
std::vector<double> Pool(const Histogram& h, int ox, int oy) {
  const int blocks = h.width() / kPool + 2;
  std::vector<double> pooled(static_cast<size_t>(blocks) * blocks * kBins, 0.0);
  double total = 0.0;
  for (int b = 0; b < kBins; ++b) {
    for (int iy = -h.half; iy <= h.half; ++iy) {
      for (int ix = -h.half; ix <= h.half; ++ix) {
        const double v = h.At(ix, iy, b);
        if (v == 0.0) continue;
        const int bx = (ix + h.half + ox) / kPool;
        const int by = (iy + h.half + oy) / kPool;
        pooled[(static_cast<size_t>(b) * blocks + by) * blocks + bx] += v;
        total += v;
      }
    }
  }
  for (double& v : pooled) v /= total;
  return pooled;
}

double TotalVariation(const std::vector<double>& p, const std::vector<double>& q) {
  double sum = 0.0;
  for (size_t i = 0; i < p.size(); ++i) sum += std::abs(p[i] - q[i]);
  return 0.5 * sum;
}

// Compares the density of a chain with the brute-force enumeration of its configurations.
//
// What the convolution must satisfy. Every state of every module has an orientation that is a
// whole number of 6-degree bins here (18 and 24 degrees), so each configuration's mass stays in
// the bin of its exact end orientation, and the number of configurations per bin must match
// exactly. Within a bin, the mass of one configuration c is moved module by module and split
// bilinearly among the four nearest cell centres each time. A bilinear split of a unit mass at
// fractional offset f (per axis) puts 1 - f at the lower and f at the upper centre: its mean is
// the exact position and its variance is f (1 - f) <= 1/4 cell^2 per axis. So, viewing c's mass
// as the distribution of a random position X_c (in cells):
//   - E[X_c] = e_c, the exact end position: the per-bin centroid of the density equals the
//     brute-force centroid of the exact positions (up to the storage precision);
//   - Var(X_c) grows by at most 1/4 per axis per module (appending only shifts the mass; when a
//     module is prepended the old spread is rotated, which keeps the trace of the covariance),
//     so after k modules tr Cov(X_c) <= k/2 cell^2 (and <= k/4 per axis when appending):
//     0 <= second moment of the density - second moment of the exact positions <= N k/2.
//   - Pooled total variation. Brute force puts c at r_c = round(e_c), |e_c - r_c| <= 1/2 per
//     axis. Both pooled histograms are averages over configurations, so (coupling) TV is at most
//     the mean over c of P(block(X_c) != block(r_c)). For integer positions and block edges
//     shifted by a uniform whole number of cells o in [0, B), two positions a distance d apart
//     (per axis) are split by an edge with probability min(d, B) / B. Averaging TV over all B x B
//     shifts therefore gives
//       mean TV <= (E|X_x - r_x| + E|X_y - r_y|) / B
//               <= (sqrt(Var_x + 1/4) + sqrt(Var_y + 1/4)) / B      (Cauchy-Schwarz)
//               <= sqrt(2 (tr Cov + 1/2)) / B <= sqrt(k + 1) / B,
//     the a-priori bound asserted below. Using the measured excess variance V (which the moment
//     check bounds by k/2) and the brute-force rounding D = mean |e_c - r_c|^2 in place of the
//     worst cases gives the tighter a-posteriori bound sqrt(2 (V + D)) / B (Jensen), asserted
//     too. Rounding the stored cells (kStorage relative) moves the normalized histogram by at
//     most about kStorage in TV, added to both bounds. The measured values are printed and
//     recorded as test properties.
struct ComparisonResult {
  double tv_shift0 = 0.0;  // blocks with no shift
  double tv_mean = 0.0;    // mean over all kPool x kPool shifts of the blocks
  double prior_bound = 0.0;
  double posterior_bound = 0.0;
  double excess_variance = 0.0;  // mean over configurations of tr Cov(X_c), cell^2
  double mass_error = 0.0;       // |total mass - configurations| / configurations
};

ComparisonResult CompareWithBruteForce(const std::vector<RevoluteSpec>& chain, bool append_path) {
  const int k = static_cast<int>(chain.size());
  const DensityFunction density = BuildChainDensity(ModulesOf(chain), {}, {.threads = 1});
  SCOPED_TRACE("chain of " + std::to_string(k) + " modules");
  EXPECT_DOUBLE_EQ(density.spec().cell_size, kCell);
  EXPECT_EQ(density.spec().orientation_bins, kBins);

  double reach_cells = 0.0;
  for (const RevoluteSpec& m : chain) reach_cells += m.length / kCell;
  const int half = static_cast<int>(std::ceil(reach_cells)) + k + 2;

  // Brute force.
  Histogram nearest(half);
  std::array<Moments, kBins> exact{};  // exact end positions, in cells
  std::set<int> brute_bins;
  double count = 0.0, rounding = 0.0;
  ForEachConfiguration(chain, [&](double x, double y, double theta) {
    const double u = x / kCell, v = y / kCell;
    const int bin = NearestBin(theta);
    // Every orientation is a whole number of bins away from bin 30 (orientation 0).
    EXPECT_NEAR(std::remainder(theta - (-kPi + bin * kBinWidth), 2 * kPi), 0.0, 1e-9);
    const long ix = std::lround(u), iy = std::lround(v);
    nearest.At(static_cast<int>(ix), static_cast<int>(iy), bin) += 1.0;
    exact[static_cast<size_t>(bin)].Add(1.0, u, v);
    brute_bins.insert(bin);
    count += 1.0;
    rounding += (u - ix) * (u - ix) + (v - iy) * (v - iy);
  });
  double expected_count = 1.0;
  for (const RevoluteSpec& m : chain) expected_count *= m.states;
  EXPECT_EQ(count, expected_count);

  EXPECT_EQ(std::set<int>(density.occupied_bins().begin(), density.occupied_bins().end()),
            brute_bins);
  EXPECT_TRUE(std::is_sorted(density.occupied_bins().begin(), density.occupied_bins().end()));
  const double mass_error = std::abs(density.TotalMass() - count) / count;
  EXPECT_LE(mass_error, kStorage);

  // The density cell by cell, with its moments about the exact centroid of each bin (central
  // moments keep the storage tolerance proportional to the spread, not to the distance from
  // the base).
  Histogram dense(half);
  double excess = 0.0;
  for (int b : brute_bins) {
    SCOPED_TRACE("orientation bin " + std::to_string(b));
    const Moments& e = exact[static_cast<size_t>(b)];
    const double mu_x = e.sx / e.mass, mu_y = e.sy / e.mass;
    const double exact_xx = e.sxx - e.sx * mu_x, exact_yy = e.syy - e.sy * mu_y;
    double mass = 0, first_x = 0, first_y = 0, abs_x = 0, abs_y = 0, second_x = 0, second_y = 0;
    for (int iy = density.min_iy(); iy < density.min_iy() + density.size_y(); ++iy) {
      for (int ix = density.min_ix(); ix < density.min_ix() + density.size_x(); ++ix) {
        const double m = density.CellMass(ix, iy, b);
        EXPECT_GE(m, 0.0);
        if (m == 0.0) continue;
        dense.At(ix, iy, b) += m;
        const double dx = ix - mu_x, dy = iy - mu_y;
        mass += m;
        first_x += m * dx;
        first_y += m * dy;
        abs_x += m * std::abs(dx);
        abs_y += m * std::abs(dy);
        second_x += m * dx * dx;
        second_y += m * dy * dy;
      }
    }
    // Each stored cell is within kStorage (relative) of the exact convolution.
    EXPECT_NEAR(mass, e.mass, kStorage * e.mass);
    EXPECT_NEAR(first_x / e.mass, 0.0, kStorage * abs_x / e.mass + 1e-9) << "centroid x";
    EXPECT_NEAR(first_y / e.mass, 0.0, kStorage * abs_y / e.mass + 1e-9) << "centroid y";
    const double excess_x = (second_x - exact_xx) / e.mass;
    const double excess_y = (second_y - exact_yy) / e.mass;
    const double tol_x = kStorage * second_x / e.mass + 1e-9;
    const double tol_y = kStorage * second_y / e.mass + 1e-9;
    EXPECT_GE(excess_x + excess_y, -(tol_x + tol_y));
    EXPECT_LE(excess_x + excess_y, k / 2.0 + tol_x + tol_y);
    if (append_path) {
      EXPECT_GE(excess_x, -tol_x);
      EXPECT_LE(excess_x, k / 4.0 + tol_x);
      EXPECT_GE(excess_y, -tol_y);
      EXPECT_LE(excess_y, k / 4.0 + tol_y);
    }
    excess += second_x - exact_xx + second_y - exact_yy;
  }

  ComparisonResult r;
  r.excess_variance = std::max(0.0, excess / count);
  const std::vector<double> p_aligned = Pool(nearest, 0, 0);
  r.tv_shift0 = TotalVariation(p_aligned, Pool(dense, 0, 0));
  for (int oy = 0; oy < kPool; ++oy) {
    for (int ox = 0; ox < kPool; ++ox) {
      r.tv_mean += TotalVariation(Pool(nearest, ox, oy), Pool(dense, ox, oy));
    }
  }
  r.tv_mean /= kPool * kPool;
  r.prior_bound = std::sqrt(k + 1.0) / kPool;
  r.posterior_bound = std::sqrt(2.0 * (r.excess_variance + rounding / count)) / kPool;
  r.mass_error = mass_error;
  EXPECT_LE(r.tv_mean, r.prior_bound + kStorage);
  EXPECT_LE(r.tv_mean, r.posterior_bound + kStorage);
  return r;
}

void Report(const std::string& name, int k, const ComparisonResult& r) {
  std::cout << name << " k=" << k << ": TV(blocks unshifted)=" << r.tv_shift0
            << " TV(mean over shifts)=" << r.tv_mean << " a-posteriori bound=" << r.posterior_bound
            << " a-priori bound=" << r.prior_bound << " excess variance=" << r.excess_variance
            << " cell^2, relative mass error=" << r.mass_error << "\n";
  ::testing::Test::RecordProperty("tv_shift0", std::to_string(r.tv_shift0));
  ::testing::Test::RecordProperty("tv_mean", std::to_string(r.tv_mean));
  ::testing::Test::RecordProperty("tv_posterior_bound", std::to_string(r.posterior_bound));
}

// Same box, same occupied bins and exactly the same mass in every cell.
void ExpectSameDensity(const DensityFunction& a, const DensityFunction& b) {
  EXPECT_EQ(a.occupied_bins(), b.occupied_bins());
  EXPECT_EQ(a.min_ix(), b.min_ix());
  EXPECT_EQ(a.min_iy(), b.min_iy());
  EXPECT_EQ(a.size_x(), b.size_x());
  EXPECT_EQ(a.size_y(), b.size_y());
  for (int bin : a.occupied_bins()) {
    for (int iy = a.min_iy(); iy < a.min_iy() + a.size_y(); ++iy) {
      for (int ix = a.min_ix(); ix < a.min_ix() + a.size_x(); ++ix) {
        ASSERT_EQ(a.CellMass(ix, iy, bin), b.CellMass(ix, iy, bin))
            << "cell (" << ix << ", " << iy << ") bin " << bin;
      }
    }
  }
}

class PaperChainDensityTest : public ::testing::TestWithParam<int> {};

TEST_P(PaperChainDensityTest, MatchesBruteForceEnumeration) {
  const int k = GetParam();
  const ComparisonResult r = CompareWithBruteForce(PaperChain(k), /*append_path=*/true);
  Report("paper", k, r);
}

INSTANTIATE_TEST_SUITE_P(OneToEightModules, PaperChainDensityTest, ::testing::Range(1, 9));

class MixedChainDensityTest : public ::testing::TestWithParam<int> {};

TEST_P(MixedChainDensityTest, MatchesBruteForceEnumeration) {
  const int k = GetParam();
  const ComparisonResult r = CompareWithBruteForce(MixedChain(k), /*append_path=*/false);
  Report("mixed", k, r);
}

INSTANTIATE_TEST_SUITE_P(OneToEightModules, MixedChainDensityTest, ::testing::Range(1, 9));

TEST(ChainDensityTest, OrientationCombOfThePaperModule) {
  // 18-degree joints on 6-degree bins: orientations 0 + 18 m degrees, bins 30 + 3 m (mod 60).
  const DensityFunction one = BuildChainDensity(ModulesOf(PaperChain(1)));
  EXPECT_EQ(one.occupied_bins(), (std::vector<int>{24, 27, 30, 33, 36}));
  const DensityFunction six = BuildChainDensity(ModulesOf(PaperChain(6)));
  std::vector<int> comb;
  for (int b = 0; b < kBins; b += 3) comb.push_back(b);
  EXPECT_EQ(six.occupied_bins(), comb);
}

TEST(ChainDensityTest, ThreadCountDoesNotChangeTheResult) {
  const std::vector<Module> modules = ModulesOf(PaperChain(6));
  const DensityFunction serial = BuildChainDensity(modules, {}, {.threads = 1});
  const DensityFunction parallel = BuildChainDensity(modules, {}, {.threads = 2});
  ExpectSameDensity(serial, parallel);
}

TEST(ChainDensityTest, BatchedLookupEqualsSingleLookups) {
  const DensityFunction f = BuildChainDensity(ModulesOf(PaperChain(6)));
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> position(-7.0, 7.0), angle(-kPi, kPi);
  std::vector<Pose2> poses;
  for (int k = 0; k < 100; ++k) poses.emplace_back(position(rng), position(rng), angle(rng));
  poses.emplace_back(100.0, 0.0, 0.0);
  for (size_t n : {size_t{0}, size_t{1}, size_t{15}, size_t{16}, size_t{17}, poses.size()}) {
    std::vector<double> out(n, -1.0);
    f.Lookup(std::span<const Pose2>(poses.data(), n), out);
    for (size_t k = 0; k < n; ++k) ASSERT_EQ(out[k], f.Lookup(poses[k])) << n << " " << k;
  }
  std::vector<double> wrong(3);
  EXPECT_THROW(f.Lookup(std::span<const Pose2>(poses.data(), 4), wrong), std::invalid_argument);
  // A default density (no chain) reads zero everywhere.
  const DensityFunction empty;
  EXPECT_EQ(empty.Lookup(Pose2(0, 0, 0)), 0.0);
  EXPECT_EQ(empty.TotalMass(), 0.0);
}

TEST(DensityCodesTest, RoundTripWithinTheDocumentedPrecision) {
  const double scale = 3.5e7;
  EXPECT_EQ(EncodeDensity(0.0, scale), 0);
  EXPECT_EQ(DecodeDensity(0, scale), 0.0);
  EXPECT_EQ(EncodeDensity(-1.0, scale), 0);
  EXPECT_EQ(EncodeDensity(scale * 0x1p-63, scale), 0);  // below the smallest code
  EXPECT_NEAR(DecodeDensity(EncodeDensity(scale, scale), scale), scale, 0.0);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> octave(-61.0, 0.0);
  uint16_t previous_code = 0;
  double previous_value = 0.0;
  std::vector<double> values;
  for (int k = 0; k < 20000; ++k) values.push_back(scale * std::exp2(octave(rng)));
  std::sort(values.begin(), values.end());
  for (double v : values) {
    const uint16_t code = EncodeDensity(v, scale);
    ASSERT_NE(code, 0) << v;
    const double back = DecodeDensity(code, scale);
    ASSERT_LE(std::abs(back - v), kStorage * v) << v;
    // Monotone: a larger value never gets a smaller code.
    if (v > previous_value) {
      ASSERT_GE(code, previous_code);
    }
    previous_code = code;
    previous_value = v;
  }
}

TEST(ChainDensityTest, RejectsBadSpecsAndEmptyChains) {
  const std::vector<Module> modules = ModulesOf(PaperChain(2));
  EXPECT_THROW(BuildChainDensity({}), std::invalid_argument);
  EXPECT_THROW(BuildChainDensity(modules, {.cell_size = 0.0}), std::invalid_argument);
  EXPECT_THROW(BuildChainDensity(modules, {.cell_size = -0.1}), std::invalid_argument);
  EXPECT_THROW(BuildChainDensity(modules, {.cell_size = std::nan("")}), std::invalid_argument);
  EXPECT_THROW(BuildChainDensity(modules, {.cell_size = 0.1, .orientation_bins = 0}),
               std::invalid_argument);
  EXPECT_THROW(SectionDensities::Build(MakePaperManipulator(3), {.cell_size = 0.0}),
               std::invalid_argument);
}

// The section densities of the default manipulator, built once per test program run (ctest
// runs each test case in its own process, so this is once per test that uses it).
class PaperSectionsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    manipulator_ = std::make_unique<Manipulator>(MakePaperManipulator(17));
    sections_ = std::make_unique<SectionDensities>(SectionDensities::Build(*manipulator_));
  }
  static void TearDownTestSuite() {
    sections_.reset();
    manipulator_.reset();
  }
  static const SectionDensities& sections() { return *sections_; }

 private:
  static std::unique_ptr<Manipulator> manipulator_;
  static std::unique_ptr<SectionDensities> sections_;
};
std::unique_ptr<Manipulator> PaperSectionsTest::manipulator_;
std::unique_ptr<SectionDensities> PaperSectionsTest::sections_;

TEST_F(PaperSectionsTest, MassOfEachSectionIsItsNumberOfConfigurations) {
  ASSERT_EQ(sections().num_modules(), 17);
  double worst = 0.0;
  for (int i = 0; i <= 15; ++i) {
    const double expected = std::pow(5.0, 16 - i);
    const double mass = sections().AfterModule(i).TotalMass();
    EXPECT_NEAR(mass, expected, 0.02 * expected) << "section after module " << i;
    // Exact up to the storage precision of the cells (float storage kept it within 1e-5;
    // 16-bit codes round each cell to 2^-11, which short sections with few cells show).
    EXPECT_NEAR(mass, expected, kStorage * expected) << "section after module " << i;
    worst = std::max(worst, std::abs(mass - expected) / expected);
  }
  std::cout << "paper-17 sections: worst relative mass error " << worst << "\n";
  RecordProperty("worst_relative_mass_error", std::to_string(worst));
  const size_t bytes = sections().memory_bytes();
  std::cout << "paper-17 section densities: " << bytes / (1024.0 * 1024.0) << " MiB\n";
  RecordProperty("memory_bytes", std::to_string(bytes));
  EXPECT_LT(bytes, size_t{150} << 20);
  // Every section of five or more modules fills the whole comb.
  std::vector<int> comb;
  for (int b = 0; b < kBins; b += 3) comb.push_back(b);
  for (int i = 0; i <= 11; ++i) EXPECT_EQ(sections().AfterModule(i).occupied_bins(), comb);
  // A section of n modules reaches at most n from its base.
  for (int i = 0; i <= 15; ++i) {
    const DensityFunction& f = sections().AfterModule(i);
    const int reach_cells = 10 * (16 - i) + 1;
    EXPECT_GE(f.min_ix(), -reach_cells);
    EXPECT_LE(f.min_ix() + f.size_x() - 1, reach_cells);
    EXPECT_GE(f.min_iy(), -reach_cells);
    EXPECT_LE(f.min_iy() + f.size_y() - 1, reach_cells);
  }
}

TEST_F(PaperSectionsTest, ShortSectionsEqualTheChainDensities) {
  // The iterative build (eq. 7) and the chain build agree on short sections.
  for (int n = 1; n <= 4; ++n) {
    const DensityFunction chain = BuildChainDensity(ModulesOf(PaperChain(n)));
    const DensityFunction& section = sections().AfterModule(16 - n);
    ExpectSameDensity(section, chain);
  }
}

// The paper module's states are symmetric about the x axis, so mirroring y and the
// orientation (bin b, centred on -pi + b w, maps to the bin centred on pi - b w, i.e. 60 - b)
// maps every section density to itself. Checked on the full functions the convolution builds,
// before the build folds them to half (MirroredHalvesEqualTheFullFunctions).
TEST_F(PaperSectionsTest, SymmetricAboutTheXAxis) {
  DensityBuildOptions full;
  full.fold_mirror_symmetry = false;
  const SectionDensities unfolded =
      SectionDensities::Build(MakePaperManipulator(17), DensityGridSpec{}, full);
  for (int i : {0, 5, 11, 15}) {
    const DensityFunction& f = unfolded.AfterModule(i);
    ASSERT_FALSE(f.mirrored());
    SCOPED_TRACE("section after module " + std::to_string(i));
    EXPECT_EQ(f.min_iy(), -(f.min_iy() + f.size_y() - 1));
    double worst = 0.0;
    int checked = 0;
    for (int b : f.occupied_bins()) {
      const int mirror = (kBins - b) % kBins;
      for (int iy = f.min_iy(); iy < f.min_iy() + f.size_y(); ++iy) {
        for (int ix = f.min_ix(); ix < f.min_ix() + f.size_x(); ++ix) {
          const double a = f.CellMass(ix, iy, b);
          const double m = f.CellMass(ix, -iy, mirror);
          const double scale = std::max(a, m);
          if (scale == 0.0) continue;
          ++checked;
          worst = std::max(worst, std::abs(a - m) / scale);
          ASSERT_LE(std::abs(a - m), 1e-5 * scale)
              << "cell (" << ix << ", " << iy << ") bin " << b << ": " << a << " vs " << m;
        }
      }
    }
    EXPECT_GT(checked, 0);
    std::cout << "section after module " << i << ": worst relative asymmetry " << worst << "\n";
  }
}

// The build stores each paper-17 section by half: the same values (each code the mean of two
// mirror cells that differ in the last bits only) in half the memory.
TEST_F(PaperSectionsTest, MirroredHalvesEqualTheFullFunctions) {
  DensityBuildOptions full;
  full.fold_mirror_symmetry = false;
  const SectionDensities unfolded =
      SectionDensities::Build(MakePaperManipulator(17), DensityGridSpec{}, full);
  const double ratio =
      static_cast<double>(sections().memory_bytes()) / static_cast<double>(unfolded.memory_bytes());
  std::cout << "paper-17 mirrored / full density memory: " << ratio << "\n";
  EXPECT_LT(ratio, 0.52);
  EXPECT_GT(ratio, 0.48);
  std::mt19937 rng(5);
  for (int i = 0; i <= 15; ++i) {
    const DensityFunction& half = sections().AfterModule(i);
    const DensityFunction& whole = unfolded.AfterModule(i);
    SCOPED_TRACE("section after module " + std::to_string(i));
    ASSERT_TRUE(half.mirrored());
    ASSERT_FALSE(whole.mirrored());
    EXPECT_EQ(half.min_iy(), whole.min_iy());
    EXPECT_EQ(half.size_y(), whole.size_y());
    EXPECT_EQ(half.occupied_bins(), whole.occupied_bins());
    EXPECT_NEAR(half.TotalMass(), whole.TotalMass(), 2 * kStorage * whole.TotalMass());
    // Cells on both sides of the x axis, and lookups anywhere (also outside the box): equal
    // up to one code step (2^-10 relative) where the two mirror cells round apart.
    for (int bin : whole.occupied_bins()) {
      for (int iy = whole.min_iy(); iy < whole.min_iy() + whole.size_y(); iy += 3) {
        for (int ix = whole.min_ix(); ix < whole.min_ix() + whole.size_x(); ix += 3) {
          const double a = whole.CellMass(ix, iy, bin), b = half.CellMass(ix, iy, bin);
          ASSERT_NEAR(a, b, 2 * kStorage * std::max(a, b)) << ix << ", " << iy << " bin " << bin;
        }
      }
    }
    const double reach = 16 - i + 1;
    std::uniform_real_distribution<double> coordinate(-reach, reach), angle(-kPi, kPi);
    for (int k = 0; k < 2000; ++k) {
      const Pose2 pose(coordinate(rng), coordinate(rng), angle(rng));
      const double a = whole.Lookup(pose), b = half.Lookup(pose);
      ASSERT_NEAR(a, b, 2 * kStorage * std::max(a, b) + 1e-12 * whole.scale())
          << pose.x() << ", " << pose.y() << ", " << pose.theta();
    }
  }
}

// A chain whose states are not mirror pairs has no mirror symmetry and is stored whole.
TEST(ChainDensityTest, AsymmetricModulesAreStoredWhole) {
  Module lopsided = MakeRevoluteModule(5, 18.0 * kDegree, 1.0);
  lopsided.states.pop_back();  // -36, -18, 0, 18 degrees
  const DensityFunction f = BuildChainDensity(std::vector<Module>(4, lopsided));
  EXPECT_FALSE(f.mirrored());
  EXPECT_NEAR(f.TotalMass(), 256.0, 256.0 * kStorage);
  const DensityFunction g =
      BuildChainDensity(std::vector<Module>(4, MakeRevoluteModule(5, 18.0 * kDegree, 1.0)));
  EXPECT_TRUE(g.mirrored());
  EXPECT_NEAR(g.TotalMass(), 625.0, 625.0 * kStorage);
}

TEST_F(PaperSectionsTest, LookupIsPositiveAtExactlyReachablePoses) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> state(0, 4);
  for (int i : {0, 4, 10, 15}) {
    const DensityFunction& f = sections().AfterModule(i);
    const int n = 16 - i;
    for (int trial = 0; trial < 200; ++trial) {
      std::vector<int> states(static_cast<size_t>(n));
      for (int& s : states) s = state(rng);
      const test::Frame end = test::ChainFrames(test::PaperJoints(states)).back();
      // Each bilinear split keeps mass on both sides, so the cell nearest to the exact end
      // position always receives some of this configuration's mass.
      EXPECT_GT(f.Lookup(Pose2(end.x, end.y, end.theta)), 0.0)
          << "section after module " << i << " at (" << end.x << ", " << end.y << ", " << end.theta
          << ")";
    }
  }
}

TEST_F(PaperSectionsTest, LookupReadsTheNearestCellAndIsZeroOutsideTheReach) {
  const DensityFunction& f = sections().AfterModule(8);  // 8 modules
  for (const Pose2& far : {Pose2(100, 0, 0), Pose2(0, -100, 1.0), Pose2(-100, 100, -2.0),
                           Pose2(8.6, 0, 0), Pose2(0, 8.6, kPi / 2)}) {
    EXPECT_EQ(f.Lookup(far), 0.0) << far.x() << ", " << far.y();
  }
  // At a bin centre and within half a cell of a cell centre, Lookup is that cell's mass.
  const double total = f.TotalMass();
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> jitter(-0.049, 0.049);
  int checked = 0;
  for (int b : f.occupied_bins()) {
    for (int iy = f.min_iy(); iy < f.min_iy() + f.size_y(); iy += 7) {
      for (int ix = f.min_ix(); ix < f.min_ix() + f.size_x(); ix += 5) {
        const double m = f.CellMass(ix, iy, b);
        const Pose2 pose(ix * kCell + jitter(rng), iy * kCell + jitter(rng), -kPi + b * kBinWidth);
        // (A bin centre may round to just below the bin: then the previous tooth enters with a
        // weight of a few ulp.)
        ASSERT_NEAR(f.Lookup(pose), m, 1e-6 * m + 1e-12 * total)
            << ix << ", " << iy << ", bin " << b;
        checked += m > 0.0;
      }
    }
  }
  EXPECT_GT(checked, 100);
}

TEST_F(PaperSectionsTest, LookupInterpolatesAcrossTheOrientationComb) {
  const DensityFunction& f = sections().AfterModule(6);  // 10 modules
  ASSERT_EQ(f.occupied_bins().size(), 20u);
  int checked = 0;
  for (int b : f.occupied_bins()) {
    const int next = (b + 3) % kBins;  // the next tooth of the comb, across the wrap for 57
    for (int iy = f.min_iy(); iy < f.min_iy() + f.size_y(); iy += 3) {
      for (int ix = f.min_ix(); ix < f.min_ix() + f.size_x(); ix += 3) {
        const double lo = f.CellMass(ix, iy, b);
        const double hi = f.CellMass(ix, iy, next);
        if (lo == 0.0 && hi == 0.0) continue;
        // The bins between two teeth are empty: a nearest-bin read would give zero.
        ASSERT_EQ(f.CellMass(ix, iy, (b + 1) % kBins), 0.0);
        ASSERT_EQ(f.CellMass(ix, iy, (b + 2) % kBins), 0.0);
        const double x = ix * kCell, y = iy * kCell;
        const double halfway = f.Lookup(Pose2(x, y, -kPi + (b + 1.5) * kBinWidth));
        ASSERT_GE(halfway, std::min(lo, hi) * (1 - 1e-9));
        ASSERT_LE(halfway, std::max(lo, hi) * (1 + 1e-9));
        ASSERT_GT(halfway, 0.0);
        ASSERT_NEAR(halfway, 0.5 * (lo + hi), 1e-6 * (lo + hi));
        const double third = f.Lookup(Pose2(x, y, -kPi + (b + 1.0) * kBinWidth));
        ASSERT_NEAR(third, (2.0 * lo + hi) / 3.0, 1e-6 * (lo + hi)) << "bin " << b;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(MixedSectionsTest, MassOfEachSectionIsTheProductOfTheStateCounts) {
  std::vector<Module> modules;
  for (int i = 0; i < 7; ++i) {
    modules.push_back(i % 2 == 0 ? MakeRevoluteModule(5, 18 * kDegree, 1.0)
                                 : MakeRevoluteModule(3, 24 * kDegree, 0.7));
  }
  const Manipulator m("mixed-7", modules);
  ASSERT_FALSE(m.identical_modules());
  const SectionDensities sections = SectionDensities::Build(m);
  ASSERT_EQ(sections.num_modules(), 7);
  for (int i = 0; i <= 5; ++i) {
    double expected = 1.0;
    for (int j = i + 1; j < 7; ++j)
      expected *= static_cast<double>(modules[static_cast<size_t>(j)].states.size());
    EXPECT_NEAR(sections.AfterModule(i).TotalMass(), expected, kStorage * expected)
        << "section after module " << i;
    // Each section is the chain density of the modules after i.
    const DensityFunction chain =
        BuildChainDensity(std::vector<Module>(modules.begin() + i + 1, modules.end()));
    ExpectSameDensity(sections.AfterModule(i), chain);
  }
  EXPECT_GT(sections.memory_bytes(), 0u);
}

// The stored codes, scale, bins and box of every section, exactly.
void ExpectSameCodes(const SectionDensities& a, const SectionDensities& b) {
  ASSERT_EQ(a.num_modules(), b.num_modules());
  for (int i = 0; i + 1 < a.num_modules(); ++i) {
    const DensityFunction& fa = a.AfterModule(i);
    const DensityFunction& fb = b.AfterModule(i);
    EXPECT_EQ(fa.occupied_bins(), fb.occupied_bins()) << "section after module " << i;
    EXPECT_EQ(fa.min_ix(), fb.min_ix()) << "section after module " << i;
    EXPECT_EQ(fa.min_iy(), fb.min_iy()) << "section after module " << i;
    EXPECT_EQ(fa.size_x(), fb.size_x()) << "section after module " << i;
    EXPECT_EQ(fa.size_y(), fb.size_y()) << "section after module " << i;
    EXPECT_EQ(fa.mirrored(), fb.mirrored()) << "section after module " << i;
    EXPECT_EQ(fa.scale(), fb.scale()) << "section after module " << i;
    EXPECT_TRUE(std::ranges::equal(fa.codes(), fb.codes())) << "section after module " << i;
  }
}

// Modules that differ (built by the general convolution, in parallel over output planes),
// with a 20-degree joint whose turns fall between 6-degree bins, so that mass is split
// between two output bins.
TEST(MixedSectionsTest, ThreadCountDoesNotChangeTheCodes) {
  const std::vector<Module> modules = {
      MakeRevoluteModule(5, 18 * kDegree, 1.0), MakeRevoluteModule(3, 20 * kDegree, 0.7),
      MakeRevoluteModule(5, 18 * kDegree, 1.0), MakeRevoluteModule(3, 24 * kDegree, 0.7),
      MakeRevoluteModule(3, 20 * kDegree, 0.7), MakeRevoluteModule(5, 18 * kDegree, 1.0)};
  const Manipulator m("mixed-6", modules);
  ASSERT_FALSE(m.identical_modules());
  // One orientation bin: both bins a turn splits mass between are the same bin.
  for (const DensityGridSpec spec : {DensityGridSpec{}, DensityGridSpec{0.1, 1}}) {
    const SectionDensities one = SectionDensities::Build(m, spec, {.threads = 1});
    EXPECT_GT(one.AfterModule(0).TotalMass(), 0.0);
    for (int threads : {2, 3}) {
      SCOPED_TRACE(::testing::Message()
                   << spec.orientation_bins << " bins, " << threads << " threads");
      ExpectSameCodes(one, SectionDensities::Build(m, spec, {.threads = threads}));
    }
  }
}

}  // namespace
}  // namespace densik

namespace densik {
namespace {

TEST(DensityFromCodesTest, RebuildsTheSameFunctionAndRejectsInconsistentParts) {
  const Module module = MakeRevoluteModule(5, 18.0 * std::numbers::pi / 180.0, 1.0);
  const DensityFunction f = BuildChainDensity(std::vector<Module>(4, module));
  const DensityFunction g =
      DensityFunction::FromCodes(f.spec(), f.min_ix(), f.min_iy(), f.size_x(), f.size_y(),
                                 f.occupied_bins(), f.scale(), f.codes(), f.mirrored());
  ASSERT_TRUE(f.mirrored());
  EXPECT_TRUE(g.mirrored());
  EXPECT_TRUE(std::ranges::equal(g.codes(), f.codes()));
  EXPECT_EQ(g.occupied_bins(), f.occupied_bins());
  for (double x = -4.0; x <= 4.0; x += 0.37) {
    for (double y = -4.0; y <= 4.0; y += 0.41) {
      for (double theta = -3.1; theta < 3.1; theta += 0.29) {
        ASSERT_EQ(g.Lookup(Pose2(x, y, theta)), f.Lookup(Pose2(x, y, theta)));
      }
    }
  }
  std::vector<uint16_t> short_codes(f.codes().begin(), f.codes().end() - 1);
  EXPECT_THROW(DensityFunction::FromCodes(f.spec(), f.min_ix(), f.min_iy(), f.size_x(), f.size_y(),
                                          f.occupied_bins(), f.scale(), short_codes, true),
               std::invalid_argument);
  std::vector<int> unsorted = f.occupied_bins();
  std::swap(unsorted.front(), unsorted.back());
  EXPECT_THROW(DensityFunction::FromCodes(f.spec(), f.min_ix(), f.min_iy(), f.size_x(), f.size_y(),
                                          unsorted, f.scale(), f.codes(), true),
               std::invalid_argument);
  EXPECT_THROW(DensityFunction::FromCodes(f.spec(), f.min_ix(), f.min_iy(), f.size_x(), f.size_y(),
                                          f.occupied_bins(), -1.0, f.codes(), true),
               std::invalid_argument);
  // Half the codes read as a whole function, or a mirrored one over a lopsided box or comb.
  EXPECT_THROW(DensityFunction::FromCodes(f.spec(), f.min_ix(), f.min_iy(), f.size_x(), f.size_y(),
                                          f.occupied_bins(), f.scale(), f.codes(), false),
               std::invalid_argument);
  EXPECT_THROW(
      DensityFunction::FromCodes(f.spec(), f.min_ix(), f.min_iy() + 1, f.size_x(), f.size_y(),
                                 f.occupied_bins(), f.scale(), f.codes(), true),
      std::invalid_argument);
  std::vector<int> lopsided = f.occupied_bins();
  lopsided.back() += 1;
  EXPECT_THROW(DensityFunction::FromCodes(f.spec(), f.min_ix(), f.min_iy(), f.size_x(), f.size_y(),
                                          lopsided, f.scale(), f.codes(), true),
               std::invalid_argument);
}

// Found by tests/fuzz (solve): a pose beyond 2^30 cells made the cell index INT_MIN minus the
// box's corner, a signed overflow (UBSan), for a one-module chain whose box starts at x > 0.
TEST(DensityLookupTest, FarPosesAndCellsReadZero) {
  const Module module = MakeRevoluteModule(5, 18.0 * std::numbers::pi / 180.0, 1.0);
  const DensityFunction f = BuildChainDensity(std::vector<Module>(1, module));
  ASSERT_GT(f.min_ix(), 0);
  for (double x : {1e12, -1e12, 3e9, -3e9}) {
    EXPECT_EQ(f.Lookup(Pose2(x, 0.0, 0.0)), 0.0);
    EXPECT_EQ(f.Lookup(Pose2(0.9, x, 0.0)), 0.0);
  }
  EXPECT_GT(f.Lookup(Pose2(1.0, 0.0, 0.0)), 0.0);
  constexpr int kMin = std::numeric_limits<int>::min(), kMax = std::numeric_limits<int>::max();
  for (int c : {kMin, kMax}) {
    EXPECT_EQ(f.CellMass(c, 0, 30), 0.0);
    EXPECT_EQ(f.CellMass(10, c, 30), 0.0);
  }
}

// Found by tests/fuzz (density_cache): 2^30 x 2^30 cells in 16 bins wrapped the expected code
// count to 1, so a crafted cache file with a valid checksum loaded a box of 2^60 cells backed
// by one code, and the first lookup inside it read far past the codes.
TEST(DensityFromCodesTest, RejectsABoxWhoseCodeCountWraps) {
  std::vector<int> bins(16);
  for (int b = 0; b < 16; ++b) bins[static_cast<size_t>(b)] = b;
  EXPECT_THROW(DensityFunction::FromCodes(DensityGridSpec{}, 0, 0, 1 << 30, 1 << 30, bins, 1.0,
                                          std::vector<uint16_t>{0}),
               std::invalid_argument);
  EXPECT_THROW(DensityFunction::FromCodes(DensityGridSpec{}, 0, 0, 1, 1, {3}, 1.0, {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace densik
