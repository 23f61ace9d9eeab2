// Fixed balls as a case feature (issue 15; issues 11 and 12 ask for the same): the CSV column `fixed` and
// [[fixed]] boxes give balls that are never integrated, keep their velocity (zero unless the CSV prescribes
// one), and still receive contact forces.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "topple/config/load_case.h"
#include "topple/scenario/build_system.h"
#include "topple/scenario/packing.h"

using namespace topple;
namespace fs = std::filesystem;

namespace {

fs::path write_case(const std::string& name, const std::string& csv, const std::string& extra) {
    const fs::path dir = fs::temp_directory_path() / ("topple_fixed_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::ofstream(dir / "balls.csv") << csv;
    std::ofstream(dir / "case.toml") << R"([run]
steps = 200

[domain]
min = [-0.1, -0.1, -0.1]
max = [0.1, 0.1, 0.1]

[materials.glass]
density = 2500.0

[particles]
source = "csv"
file = "balls.csv"
material = "glass"

[contact]
kn = 1.0e4
ks = 5.0e3
friction = 0.5

[dem]
timestep = 1e-5
)" << extra;
    return dir / "case.toml";
}

}  // namespace

TEST(FixedBalls, CsvColumnKeepsABallInPlaceUnderLoad) {
    // Ball 1 rests on ball 0 (fixed) under gravity: ball 0 does not move although ball 1 pushes it.
    const fs::path path = write_case("csv", "id,x,y,z,radius,fixed\n0,0,0,0,0.005,1\n1,0,0,0.00999,0.005,0\n", "");
    const Case c = load_case(path.string());
    scenario::PackingReport packing;
    dem::DemSystem s = scenario::build_system(c, packing);
    for (int k = 0; k < 200; ++k) s.step();
    std::size_t fixed = s.balls.id[0] == 0 ? 0 : 1, free = 1 - fixed;
    EXPECT_TRUE(s.balls.is_fixed(fixed));
    EXPECT_FALSE(s.balls.is_fixed(free));
    EXPECT_EQ(s.balls.z[fixed], 0.0);
    EXPECT_EQ(s.balls.vz[fixed], 0.0);
    EXPECT_LT(s.balls.fz[fixed], 0.0);  // the free ball's contact force on it is computed: pushed down
    EXPECT_GT(s.balls.z[free], 0.0);
}

TEST(FixedBalls, BoxFixesTheBallsInsideAndAPrescribedVelocityIsKept) {
    const fs::path path = write_case("box",
                                     "id,x,y,z,radius,vx,fixed\n0,0,0,-0.05,0.005,0,0\n1,0,0,0.05,0.005,0,0\n"
                                     "2,0.05,0,0,0.005,0.1,1\n",
                                     "\n[[fixed]]\nmin = [-0.1, -0.1, -0.1]\nmax = [0.1, 0.1, -0.04]\n");
    const Case c = load_case(path.string());
    scenario::PackingReport packing;
    dem::DemSystem s = scenario::build_system(c, packing);
    for (int k = 0; k < 100; ++k) s.step();
    for (std::size_t b = 0; b < s.balls.size(); ++b) {
        if (s.balls.id[b] == 0) {
            EXPECT_EQ(s.balls.z[b], -0.05);  // in the box: fixed
        } else if (s.balls.id[b] == 1) {
            EXPECT_LT(s.balls.z[b], 0.05);  // free: falls
        } else {
            EXPECT_NEAR(s.balls.x[b], 0.05 + 0.1 * 100 * 1e-5, 1e-15);  // fixed in the CSV, prescribed velocity
        }
    }
}
