#include "topple/cfd/boundary.h"

#include <algorithm>

namespace topple::cfd {

double inlet_velocity(const FaceBoundary& b, double t) {
    if (b.ramp_time > 0 && t < b.ramp_time) return b.velocity * (t / b.ramp_time);
    return b.velocity;
}

std::string to_string(BoundaryKind k) {
    switch (k) {
        case BoundaryKind::wall: return "wall";
        case BoundaryKind::slip: return "slip";
        case BoundaryKind::velocity_inlet: return "velocity_inlet";
        case BoundaryKind::pressure_outlet: return "pressure_outlet";
        case BoundaryKind::zero_gradient: return "zero_gradient";
    }
    return "?";
}

void fill_zero_gradient_ghosts(PaddedField& f) {
    const Index3 n = f.extent();
    auto clamp = [](int i, int m) { return std::clamp(i, 0, m - 1); };
    // Every ghost (faces, edges and corners of the padded box) takes the nearest interior value.
    for (int k = -1; k <= n[2]; ++k)
        for (int j = -1; j <= n[1]; ++j)
            for (int i = -1; i <= n[0]; ++i) {
                const bool ghost = i < 0 || i >= n[0] || j < 0 || j >= n[1] || k < 0 || k >= n[2];
                if (ghost) f(i, j, k) = f(clamp(i, n[0]), clamp(j, n[1]), clamp(k, n[2]));
            }
}

void fill_tangential_ghosts(PaddedField& u, int a, const BoxBoundaries& faces) {
    const Index3 n = u.extent();
    for (int d = 0; d < 3; ++d) {
        if (d == a) continue;
        // the two axes other than d span the ghost layer
        const int p = (d + 1) % 3, q = (d + 2) % 3;
        for (int side = 0; side < 2; ++side) {
            const FaceBoundary& b = faces[face_number(d, side)];
            const int ghost = side == 0 ? -1 : n[d];
            const int inside = side == 0 ? 0 : n[d] - 1;
            double sign = 1, shift = 0;  // ghost = shift + sign * inside
            switch (b.kind) {
                case BoundaryKind::wall:
                    sign = -1;
                    shift = 2 * b.wall_velocity[a];
                    break;
                case BoundaryKind::velocity_inlet: sign = -1; break;
                case BoundaryKind::slip:
                case BoundaryKind::pressure_outlet:
                case BoundaryKind::zero_gradient: break;
            }
            for (int s = 0; s < n[q]; ++s)
                for (int r = 0; r < n[p]; ++r) {
                    Index3 g{}, in{};
                    g[d] = ghost;
                    in[d] = inside;
                    g[p] = in[p] = r;
                    g[q] = in[q] = s;
                    u(g) = shift + sign * u(in);
                }
        }
    }
}

}  // namespace topple::cfd
