// The Ergun test's references (scenario/ergun.h), against PHYSICS.md 10a: on a uniform bed (d = 1 mm, eps = 0.45,
// L = 15.6 mm, rho_f = 1000, mu = 1.5e-3) the Ergun equation per cell column is the Ergun equation, and the Di
// Felice law per cell column gives the table's Di Felice column (the fixed-bed balance -dp/dz = n f_d / eps of
// model A): 5.10, 10.24, 20.56, 52.81, 112.5, 255.9 Pa at U = 0.5, 1, 2, 5, 10, 20 mm/s. A bed looser in some
// columns drops less pressure than the Ergun equation with its mean porosity (parallel flow).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "topple/scenario/ergun.h"

using namespace topple;
using namespace topple::scenario;

namespace {

cfd::GridGeometry column_grid() {
    cfd::GridGeometry g;
    g.origin = {0, 0, 0};
    g.spacing = {0.004, 0.004, 0.0039};  // the bed, 15.6 mm, is four cell layers
    g.cells = {3, 2, 6};
    return g;
}

}  // namespace

TEST(Ergun, ReferencesReproducePhysics10a) {
    const cfd::GridGeometry g = column_grid();
    std::vector<double> eps(g.cell_count(), 1.0);
    for (int k = 1; k <= 4; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 3; ++i) eps[g.cell_index(i, j, k)] = 0.45;
    const double z0 = 0.0039, z1 = 5 * 0.0039, d = 0.001, rho = 1000, mu = 1.5e-3;
    ErgunBed bed{0.45, d, z1 - z0};
    const double u[] = {0.0005, 0.001, 0.002, 0.005, 0.01, 0.02};
    const double table_ergun[] = {5.87, 11.82, 23.96, 62.38, 133.0, 298.9};  // PHYSICS.md 10a
    const double table_df[] = {5.10, 10.24, 20.56, 52.81, 112.5, 255.9};
    for (int p = 0; p < 6; ++p) {
        const double ergun = ergun_pressure_drop(bed, u[p], rho, mu);
        const double columns = ergun_columns_pressure_drop(g, eps, z0, z1, d, u[p], rho, mu);
        const double gidaspow = law_columns_pressure_drop(g, eps, z0, z1, d, u[p], rho, mu, coupling::DragLaw::gidaspow,
                                                          coupling::Formulation::model_a);
        const double df = law_columns_pressure_drop(g, eps, z0, z1, d, u[p], rho, mu, coupling::DragLaw::di_felice,
                                                    coupling::Formulation::model_a);
        std::printf("U %.4f: Ergun %.4f Pa (table %.4g), per column %.4f, Gidaspow per column %.4f, Di Felice per column "
                    "%.4f (table %.4g, %+.2f %%)\n",
                    u[p], ergun, table_ergun[p], columns, gidaspow, df, table_df[p], 100 * (df / table_df[p] - 1));
        EXPECT_NEAR(ergun / table_ergun[p], 1.0, 0.005);
        EXPECT_NEAR(columns / ergun, 1.0, 1e-9);
        EXPECT_NEAR(gidaspow / ergun, 1.0, 1e-9);  // the Gidaspow dense law is Ergun per unit volume
        EXPECT_NEAR(df / table_df[p], 1.0, 0.01);
    }
}

TEST(Ergun, ALooserColumnDropsLessThanTheMeanPorositySays) {
    const cfd::GridGeometry g = column_grid();
    std::vector<double> eps(g.cell_count(), 1.0);
    for (int k = 1; k <= 4; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 3; ++i) eps[g.cell_index(i, j, k)] = i == 0 ? 0.55 : 0.40;  // mean 0.45
    const double z0 = 0.0039, z1 = 5 * 0.0039, d = 0.001;
    ErgunBed bed{0.45, d, z1 - z0};
    const double u = 1e-4;  // viscous: the inertial term is 0.1 % of the drop
    const double mean = ergun_pressure_drop(bed, u, 1000, 1.5e-3);
    const double columns = ergun_columns_pressure_drop(g, eps, z0, z1, d, u, 1000, 1.5e-3);
    // Viscous regime: parallel columns give dp = U / mean(1/R); R(0.55) and R(0.40) by the Ergun viscous term.
    auto resistance = [](double e) { return 150 * 1.5e-3 * (1 - e) * (1 - e) / (e * e * e * 1e-6) * 0.0156; };
    const double parallel = u / ((1 / resistance(0.55) + 2 / resistance(0.40)) / 3);
    std::printf("mean porosity %.4f Pa, per column %.4f Pa, viscous parallel columns %.4f Pa\n", mean, columns, parallel);
    EXPECT_LT(columns, 0.9 * mean);
    EXPECT_NEAR(columns / parallel, 1.0, 0.005);
}
