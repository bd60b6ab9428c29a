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
    const double R = p.wheel_radius_m, L = p.half_track_m;
    M << p.A(), 0.0, 0.0, p.B();
    M_inv << 1.0 / p.A(), 0.0, 0.0, 1.0 / p.B();
    C << 1.0 / R, 1.0 / R, L / R, -L / R;
    C_inv << R / 2.0, R / (2.0 * L), R / 2.0, -R / (2.0 * L);
    C_inv_M = C_inv * M;
}

}  // namespace ddmr::fw
