#include "ddmr/firmware/model.hpp"

namespace ddmr::fw {

RobotParams RobotParams::paper() {
    RobotParams p;
    p.derive();
    return p;
}

void RobotParams::derive() {
    mass_kg = m_c_kg + 2.0 * m_a_kg;
    wheel_inertia_kgm2 = m_w_kg * wheel_radius_m * wheel_radius_m / 2.0;
    body_inertia_kgm2 = m_c_kg * d_m * d_m + 2.0 * m_a_kg * half_track_m * half_track_m +
                        2.0 * m_w_kg * wheel_radius_m * wheel_radius_m;
}

Model::Model(const RobotParams& params) : p(params) {
    // Each wheel's own radius (R·1 = R exactly: equal wheels give the paper's matrices bit for bit).
    const double Rr = p.right_radius_m(), Rl = p.left_radius_m(), L = p.half_track_m;
    M << p.A(), 0.0, 0.0, p.B();
    M_inv << 1.0 / p.A(), 0.0, 0.0, 1.0 / p.B();
    C << 1.0 / Rr, 1.0 / Rl, L / Rr, -L / Rl;
    C_inv << Rr / 2.0, Rr / (2.0 * L), Rl / 2.0, -Rl / (2.0 * L);
    C_inv_M = C_inv * M;
}

}  // namespace ddmr::fw
