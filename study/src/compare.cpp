#include "ddmr/study/compare.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include <sys/wait.h>

#include "ddmr/settings/yaml_reader.hpp"

namespace ddmr::study {

using namespace ddmr::settings;
using namespace ddmr::host;

namespace fs = std::filesystem;

namespace {
const fw::DynamicLaw kLaws[] = {fw::DynamicLaw::lsm, fw::DynamicLaw::tsm, fw::DynamicLaw::twotsm, fw::DynamicLaw::pi};
const fw::KinematicLaw kKins[] = {fw::KinematicLaw::pursuit, fw::KinematicLaw::kanayama};

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}
std::string law_label(fw::DynamicLaw l) {
    switch (l) {
        case fw::DynamicLaw::lsm: return "LSM";
        case fw::DynamicLaw::tsm: return "TSM";
        case fw::DynamicLaw::twotsm: return "2TSM";
        case fw::DynamicLaw::pi: return "PI";
    }
    return "?";
}
}  // namespace

bool is_paper_scenario(const std::string& scenario) {
    for (const char* s : kPaperScenarios)
        if (scenario == s) return true;
    return false;
}

AppConfig scenario_config(const AppConfig& base, const std::string& scenario) {
    AppConfig c = base;
    if (scenario == "circle") return c;
    const auto encoders = [&](std::int64_t cpr, double delay_s) {
        c.sensors.counts_per_rev = cpr;
        c.sensors.feedback_delay_s = delay_s;
    };
    if (scenario == "eight" || scenario == "eight_fast") {
        c.trajectory.type = TrajectoryType::eight;
        // fast: twice the speed (half the period; 4× the centripetal acceleration)
        if (scenario == "eight_fast") c.trajectory.eight_period_s /= 2.0;
        // The eight's own default start, relative to its start as the paper's is to the circle's
        // (resolve_initial_pose): 0.5 m behind and left of its centre, heading 15°.
        for (bool& g : c.initial_pose_given) g = false;
    } else if (scenario == "payload") {
        c.plant.payload_time_s = c.duration_s / 2.0;
        c.plant.payload_mass_factor = 1.5;
    } else if (scenario == "encoder") {
        encoders(4096, 0.002);
    } else if (scenario == "quant1024") {
        encoders(1024, 0.0);
    } else if (scenario == "quant4096") {
        encoders(4096, 0.0);
    } else if (scenario == "quant16384") {
        encoders(16384, 0.0);
    } else if (scenario == "delay2ms") {
        encoders(0, 0.002);
    } else if (scenario == "enc1024") {
        encoders(1024, 0.002);
    } else if (scenario == "enc16384") {
        encoders(16384, 0.002);
    } else if (scenario == "torque20") {
        c.cycle.torque_limit_nm = 20.0;
    } else if (scenario == "offpath2m") {
        // 2 m inside the circle at its start, heading along it (the paper's start is 0.7 m off).
        const TrajectoryConfig& t = c.trajectory;
        c.cycle.initial_pose = {t.circle_cx_m + t.circle_radius_m - 2.0, t.circle_cy_m,
                                t.circle_phase_rad + 1.5707963267948966};
        for (bool& g : c.initial_pose_given) g = true;  // stated, not the trajectory's default start
    } else {
        throw std::invalid_argument("unknown scenario " + scenario);
    }
    c.plant.initial_pose = c.cycle.initial_pose;
    return c;
}

std::vector<CaseSpec> make_cases(const AppConfig& base) {
    std::vector<CaseSpec> cases;
    const auto add = [&](const char* sc, fw::KinematicLaw k, fw::DynamicLaw d, fw::InnerEstimator est) {
        CaseSpec s;
        s.scenario = sc;
        s.dynamic = d;
        s.kinematic = k;
        s.estimator = est;
        s.name = std::string(sc) + "-" + to_string(k) + "-" + to_string(d);
        if (est != kInnerEstimatorNames[0].value) s.name += std::string("-") + to_string(est);
        s.config = scenario_config(base, sc);
        s.config.dynamic_law = d;
        s.config.kinematic_law = k;
        s.config.cycle.inner_estimator = est;  // the PI gains are the base's (one default: fw::DynamicGains)
        cases.push_back(std::move(s));
    };
    for (const auto& est : kInnerEstimatorNames) {
        for (const char* sc : kPaperScenarios)
            for (fw::KinematicLaw k : kKins)
                for (fw::DynamicLaw d : kLaws) add(sc, k, d, est.value);
        for (const char* sc : kExtraScenarios)
            for (fw::DynamicLaw d : kLaws) add(sc, fw::KinematicLaw::kanayama, d, est.value);
    }
    return cases;
}

std::vector<CaseResult> run_cases(const std::vector<CaseSpec>& cases, int jobs, const char* what) {
    std::vector<CaseResult> results(cases.size());
    std::atomic<std::size_t> next{0}, done{0};
    std::mutex print;
    auto worker = [&] {
        for (;;) {
            const std::size_t i = next.fetch_add(1);
            if (i >= cases.size()) return;
            results[i].spec = cases[i];
            try {
                results[i].run = run(cases[i].config);
            } catch (const std::exception& e) {
                results[i].error = e.what();
            }
            const std::size_t d = done.fetch_add(1) + 1;
            std::lock_guard<std::mutex> lk(print);
            std::fprintf(stderr, "\r%s: %zu / %zu cases done", what, d, cases.size());
            if (d == cases.size()) std::fputc('\n', stderr);
        }
    };
    const int n = std::max(1, std::min<int>(jobs, static_cast<int>(cases.size())));
    std::vector<std::thread> pool;
    for (int t = 0; t < n; ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
    return results;
}

// The study's figures are the robot's (the simulated robot's true state, RunMetrics::best_*()):
// distance of the true pose to the reference, true velocities against the kinematic command.
// The firmware's own view is kept beside them: the odometry's distance and its error against the
// truth, the measured (drive-estimated) velocity errors, and the true velocities against the
// trajectory's (not the kinematic command's).
std::string metrics_csv(const std::vector<CaseResult>& rs) {
    std::ostringstream o;
    o << "case,scenario,kinematic,controller,estimator,state,rms_distance_m,max_distance_m,rms_ev_m_s,max_ev_m_s,rms_"
         "ew_rad_s,"
         "max_ew_rad_s,converge_v_s,converge_w_s,torque_tv_nm_s,peak_torque_nm,tsm_guard_hits,saturated_cycles,"
         "true_state,rms_distance_odometry_m,max_distance_odometry_m,odometry_error_rms_m,odometry_error_max_m,"
         "odometry_heading_rms_rad,rms_ev_measured_m_s,rms_ew_measured_rad_s,rms_ev_traj_m_s,rms_ew_traj_rad_s,error\n";
    o.precision(9);
    for (const CaseResult& r : rs) {
        const fw::RunMetrics& m = r.run.metrics;
        o << r.spec.name << ',' << r.spec.scenario << ',' << to_string(r.spec.kinematic) << ','
          << to_string(r.spec.dynamic) << ',' << to_string(r.spec.config.cycle.inner_estimator) << ','
          << (r.error.empty() ? fw::to_string(r.run.state) : "error") << ',' << m.best_rms_distance() << ','
          << m.best_max_distance() << ',' << m.best_rms_ev() << ',' << m.best_max_ev() << ',' << m.best_rms_ew() << ','
          << m.best_max_ew() << ',' << m.last_violation_v_s << ',' << m.last_violation_w_s << ',' << m.tv_per_s() << ','
          << m.peak_torque_nm << ',' << m.guard_hits << ',' << m.saturated_cycles << ',' << (m.truth ? 1 : 0) << ','
          << m.rms_distance() << ',' << m.max_d << ',' << m.rms(m.odo_pos) << ',' << m.odo_pos.max << ','
          << m.rms(m.odo_theta) << ',' << m.rms_ev() << ',' << m.rms_ew() << ','
          << (m.truth ? m.rms(m.ev_traj_true) : m.rms(m.ev_traj)) << ','
          << (m.truth ? m.rms(m.ew_traj_true) : m.rms(m.ew_traj)) << ",\"" << r.error << "\"\n";
    }
    return o.str();
}

std::string metrics_markdown(const std::vector<CaseResult>& rs) {
    std::ostringstream o;
    std::string scen;
    for (const CaseResult& r : rs) {
        const bool first_est = r.spec.estimator == kInnerEstimatorNames[0].value;
        const std::string key =
            r.spec.scenario + (first_est ? "" : std::string(", estimator ") + to_string(r.spec.estimator));
        if (key != scen) {
            scen = key;
            o << "\n### Scenario: " << scen << "\n\n"
              << "| kinematic | controller | estimator | RMS dist [mm] | max dist [mm] | odometry: RMS dist / error "
                 "[mm] | "
                 "RMS v_e [mm/s] | max v_e [mm/s] | RMS ω_e [mrad/s] | max ω_e [mrad/s] | measured RMS v_e / ω_e | "
                 "RMS v − v_traj / ω − ω_traj | conv. v / ω [s] | torque TV [Nm/s] | peak τ [Nm] | TSM guard |\n"
              << "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
        }
        const fw::RunMetrics& m = r.run.metrics;
        if (!r.error.empty()) {
            o << "| " << to_string(r.spec.kinematic) << " | " << law_label(r.spec.dynamic) << " | "
              << to_string(r.spec.config.cycle.inner_estimator) << " | error: " << r.error << " ||||||||||||\n";
            continue;
        }
        o << "| " << to_string(r.spec.kinematic) << " | " << law_label(r.spec.dynamic) << " | "
          << to_string(r.spec.config.cycle.inner_estimator) << " | " << fmt("%.3f", m.best_rms_distance() * 1e3)
          << " | " << fmt("%.3f", m.best_max_distance() * 1e3) << " | " << fmt("%.3f", m.rms_distance() * 1e3) << " / "
          << fmt("%.3f", m.rms(m.odo_pos) * 1e3) << " | " << fmt("%.3f", m.best_rms_ev() * 1e3) << " | "
          << fmt("%.3f", m.best_max_ev() * 1e3) << " | " << fmt("%.3f", m.best_rms_ew() * 1e3) << " | "
          << fmt("%.3f", m.best_max_ew() * 1e3) << " | " << fmt("%.3f", m.rms_ev() * 1e3) << " / "
          << fmt("%.3f", m.rms_ew() * 1e3) << " | "
          << fmt("%.3f", (m.truth ? m.rms(m.ev_traj_true) : m.rms(m.ev_traj)) * 1e3) << " / "
          << fmt("%.3f", (m.truth ? m.rms(m.ew_traj_true) : m.rms(m.ew_traj)) * 1e3) << " | "
          << fmt("%.2f", m.last_violation_v_s) << " / " << fmt("%.2f", m.last_violation_w_s) << " | "
          << fmt("%.4g", m.tv_per_s()) << " | " << fmt("%.1f", m.peak_torque_nm) << " | "
          << (r.spec.dynamic == fw::DynamicLaw::tsm ? std::to_string(m.guard_hits) : std::string("–")) << " |\n";
    }
    return o.str();
}

namespace {

const CaseResult* find(const std::vector<CaseResult>& rs, const std::string& sc, fw::KinematicLaw k, fw::DynamicLaw d,
                       fw::InnerEstimator est = kInnerEstimatorNames[0].value) {
    for (const CaseResult& r : rs)
        if (r.spec.scenario == sc && r.spec.kinematic == k && r.spec.dynamic == d && r.spec.estimator == est &&
            r.error.empty())
            return &r;
    return nullptr;
}

std::string verdict(bool holds) { return holds ? "**holds**" : "**does not hold**"; }

// The 2TSM torque split into the terms of its law (dynamic.hpp), each term's total variation from
// a full-rate telemetry file: u_eq = C⁻¹M(−M⁻¹V(q̇) + q̈_r − γ1 sig(ė)^α − γ2 sig(e)^β), τ = u_eq + u_n.
// Which term carries the chattering with encoders (the −γ1 sig(ė)^α term).
struct TvSplit {
    bool ok = false;
    double total = 0, gamma1 = 0, gamma2 = 0, feedforward = 0, u_n = 0;  // [Nm/s], both wheels
};
TvSplit tv_decomposition(const std::string& telemetry_csv, const AppConfig& cfg) {
    TvSplit r;
    std::ifstream f(telemetry_csv);
    std::string line;
    if (!f || !std::getline(f, line)) return r;
    std::map<std::string, std::size_t> col;
    {
        std::istringstream h(line);
        std::size_t i = 0;
        for (std::string c; std::getline(h, c, ','); ++i) col[c.substr(0, c.find('['))] = i;
    }
    const char* need[] = {"v",   "omega",   "dv_ref", "domega_ref", "ed_v",  "ed_omega",
                          "e_v", "e_omega", "u_n_r",  "u_n_l",      "tau_r", "tau_l"};
    std::size_t idx[12];
    for (int i = 0; i < 12; ++i) {
        const auto it = col.find(need[i]);
        if (it == col.end()) return r;
        idx[i] = it->second;
    }
    const fw::Model model(cfg.model);
    const double g1 = cfg.dynamic.gamma1, a = cfg.dynamic.alpha;
    const double b = fw::theorem1_beta(a), g2 = fw::theorem1_gamma2(g1, a);
    fw::Vec2 prev[5];
    std::uint64_t n = 0;
    std::vector<double> v;
    while (std::getline(f, line)) {
        v.clear();
        const char* p = line.c_str();
        char* end = nullptr;
        for (;;) {
            v.push_back(std::strtod(p, &end));
            if (*end != ',') break;
            p = end + 1;
        }
        if (v.size() <= *std::max_element(std::begin(idx), std::end(idx))) return r;
        const fw::Vec2 qd(v[idx[0]], v[idx[1]]), qdd_r(v[idx[2]], v[idx[3]]), ed(v[idx[4]], v[idx[5]]),
            e(v[idx[6]], v[idx[7]]);
        const fw::Vec2 cur[5] = {fw::Vec2(v[idx[10]], v[idx[11]]), model.C_inv_M * (-g1 * fw::sig(ed, a)),
                                 model.C_inv_M * (-g2 * fw::sig(e, b)),
                                 model.C_inv_M * (-model.M_inv * model.V(qd) + qdd_r), fw::Vec2(v[idx[8]], v[idx[9]])};
        if (n > 0) {
            double* acc[5] = {&r.total, &r.gamma1, &r.gamma2, &r.feedforward, &r.u_n};
            for (int i = 0; i < 5; ++i) *acc[i] += (cur[i] - prev[i]).cwiseAbs().sum();
        }
        for (int i = 0; i < 5; ++i) prev[i] = cur[i];
        ++n;
    }
    if (n < 2) return r;
    const double T = static_cast<double>(n - 1) * cfg.dt_s() * static_cast<double>(cfg.cycle.telemetry_every);
    for (double* x : {&r.total, &r.gamma1, &r.gamma2, &r.feedforward, &r.u_n}) *x /= T;
    r.ok = true;
    return r;
}

// The extra cases (Kanayama law), per estimator: the targets, the encoder ablation, the
// torque limit, the large initial error and the fast eight; the explanation of the encoder case.
std::string beyond_markdown(const AppConfig& base, const std::vector<CaseResult>& rs, const std::string& out_dir) {
    const fw::KinematicLaw K = fw::KinematicLaw::kanayama;
    using D = fw::DynamicLaw;
    std::ostringstream o;
    o << "## Beyond the paper: sensors, saturation, large errors (Kanayama law)\n\n"
      << "Issue 14's cases, each for LSM / TSM / 2TSM / PI and each inner-loop estimator (`estimator.inner`). Sensors: "
      << "`quantN` = N counts/rev, no delay; `delay2ms` = ideal encoders, 2 ms feedback delay; `encN` = both "
      << "(`encoder` is enc4096, the paper study's case); ideal = the paper circle. `torque20`: `limits.torque_nm: "
         "20`. "
      << "`offpath2m`: the start 2 m inside the circle, heading along it. `eight_fast`: the eight at half its period. "
      << "Distances are the true robot's (RMS after the transient).\n\n";
    const auto M = [&](const char* sc, D d, fw::InnerEstimator est) -> const fw::RunMetrics* {
        const CaseResult* c = find(rs, sc, K, d, est);
        return c ? &c->run.metrics : nullptr;
    };
    const auto mm = [](const fw::RunMetrics* m) {
        return m ? fmt("%.4g", m->best_rms_distance() * 1e3) : std::string("–");
    };
    const auto tv = [](const fw::RunMetrics* m) { return m ? fmt("%.4g", m->tv_per_s()) : std::string("–"); };
    // The paper case as it was before the estimators and the anti-windup (the report's reference
    // figures): the 10 % bound of its targets.
    constexpr double kPaperRmsMm = 0.05553, kPaperTv = 62.14;
    for (const auto& en : kInnerEstimatorNames) {
        const fw::InnerEstimator est = en.value;
        if (!M("circle", D::twotsm, est)) continue;
        o << "### Estimator: " << en.name << "\n\n";
        // targets
        const fw::RunMetrics *enc2 = M("encoder", D::twotsm, est), *encl = M("encoder", D::lsm, est),
                             *encp = M("encoder", D::pi, est), *t2 = M("torque20", D::twotsm, est),
                             *tp = M("torque20", D::pi, est), *o2 = M("offpath2m", D::twotsm, est),
                             *op = M("offpath2m", D::pi, est), *c2 = M("circle", D::twotsm, est);
        o << "| target (issue 14) | 2TSM | reference | met |\n|---|---:|---|---|\n";
        if (enc2 && encl)
            o << "| 2TSM torque TV, 4096 cpr + 2 ms: ≤ 500 Nm/s (stretch ≤ 200) and ≤ 2 % of LSM's | " << tv(enc2)
              << " Nm/s | LSM " << tv(encl) << " Nm/s ("
              << fmt("%.2f", 100.0 * enc2->tv_per_s() / std::max(encl->tv_per_s(), 1e-12)) << " %) | "
              << (enc2->tv_per_s() <= 500.0 && enc2->tv_per_s() <= 0.02 * encl->tv_per_s() ? "yes" : "**no**")
              << " |\n";
        if (enc2 && encp)
            o << "| 2TSM true RMS distance, 4096 cpr + 2 ms: ≤ PI's | " << mm(enc2) << " mm | PI " << mm(encp)
              << " mm | " << (enc2->best_rms_distance() <= encp->best_rms_distance() ? "yes" : "**no**") << " |\n";
        if (t2 && tp)
            o << "| 2TSM true RMS distance, 20 Nm limit: ≤ 2 × PI's | " << mm(t2) << " mm | PI " << mm(tp) << " mm ("
              << fmt("%.2f", t2->best_rms_distance() / std::max(tp->best_rms_distance(), 1e-12)) << "×) | "
              << (t2->best_rms_distance() <= 2.0 * tp->best_rms_distance() ? "yes" : "**no**") << " |\n";
        if (o2 && op)
            o << "| 2TSM true RMS distance, start 2 m off the path: ≤ 2 × PI's | " << mm(o2) << " mm | PI " << mm(op)
              << " mm (" << fmt("%.1f", o2->best_rms_distance() / std::max(op->best_rms_distance(), 1e-12)) << "×) | "
              << (o2->best_rms_distance() <= 2.0 * op->best_rms_distance() ? "yes" : "**no**") << " |\n";
        if (c2)
            o << "| 2TSM paper case (ideal sensors): within 10 % of " << kPaperRmsMm << " mm, " << kPaperTv
              << " Nm/s, or better | " << mm(c2) << " mm, " << tv(c2) << " Nm/s | before issue 14 | "
              << (c2->best_rms_distance() * 1e3 <= 1.1 * kPaperRmsMm && c2->tv_per_s() <= 1.1 * kPaperTv ? "yes"
                                                                                                         : "**no**")
              << " |\n";
        o << "\n";
        // encoder ablation
        o << "Encoder ablation: torque TV [Nm/s] and true RMS distance [mm] per law; the 2TSM's odometry error.\n\n"
          << "| sensors | TV LSM | TV TSM | TV 2TSM | TV PI | dist LSM | dist TSM | dist 2TSM | dist PI | 2TSM "
             "odometry error RMS [mm] |\n"
          << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
        for (const char* sc :
             {"circle", "quant1024", "quant4096", "quant16384", "delay2ms", "enc1024", "encoder", "enc16384"}) {
            o << "| "
              << (std::string(sc) == "circle"    ? "ideal"
                  : std::string(sc) == "encoder" ? "enc4096 (encoder)"
                                                 : sc);
            for (D d : kLaws) o << " | " << tv(M(sc, d, est));
            for (D d : kLaws) o << " | " << mm(M(sc, d, est));
            const fw::RunMetrics* m2 = M(sc, D::twotsm, est);
            o << " | " << (m2 ? fmt("%.4g", m2->rms(m2->odo_pos) * 1e3) : std::string("–")) << " |\n";
        }
        o << "\nSaturation, large errors, a faster path:\n\n"
          << "| case | law | true RMS dist [mm] | max dist [mm] | torque TV [Nm/s] | peak τ [Nm] | saturated cycles |\n"
          << "|---|---|---:|---:|---:|---:|---:|\n";
        for (const char* sc : {"torque20", "offpath2m", "eight", "eight_fast"})
            for (D d : kLaws) {
                const fw::RunMetrics* m = M(sc, d, est);
                if (!m) continue;
                o << "| " << sc << " | " << law_label(d) << " | " << mm(m) << " | "
                  << fmt("%.4g", m->best_max_distance() * 1e3) << " | " << tv(m) << " | "
                  << fmt("%.1f", m->peak_torque_nm) << " | " << m->saturated_cycles << " |\n";
            }
        o << "\n";
        if (t2 && tp && o2 && op) {
            const double ed0 =
                base.kinematic.K_y * base.trajectory.circle_speed_m_s * 2.0;  // Kanayama's ω_r step [rad/s]
            const double c = base.dynamic.gamma1 * base.dynamic.alpha / (fw::theorem1_beta(base.dynamic.alpha) + 1.0);
            const double x0 = std::pow(ed0, 2.0 - base.dynamic.alpha) / c;
            const bool fast = base.dynamic.kappa1 > 0.0 || base.dynamic.kappa2 > 0.0;  // fast terminal form (N7)
            const double tc = fw::theorem1_convergence_time(base.dynamic.gamma1, base.dynamic.alpha, x0);
            o << "- 20 Nm: the 2TSM clamps on " << t2->saturated_cycles << " cycles; with the anti-windup of e "
              << "(dynamic.hpp: e back-calculated onto the sliding-phase trajectory while clamped) its error is "
              << fmt("%.2f", t2->best_rms_distance() / std::max(tp->best_rms_distance(), 1e-12))
              << "× PI's (issue 14 measured 24 mm before the anti-windup).\n";
            if (!fast) {
                o << "- 2 m off the path: the 2TSM clamps on " << o2->saturated_cycles
                  << " cycle(s) only, so what remains is "
                  << "not wind-up but the law's own large-signal speed: Kanayama's law asks at once for ω_r ≈ K_y·v·2 "
                     "m = "
                  << fmt("%.0f", ed0)
                  << " rad/s, and from that velocity error the sliding phase of Theorem 1 (eq. 21, x0 = "
                  << "ė^(2−α)/c = " << fmt("%.1f", x0) << ") needs t_c = " << fmt("%.2f", tc)
                  << " s — about the whole transient; PI (double pole at −p) settles in tenths of a second. The gains "
                  << "(γ1 = " << base.dynamic.gamma1 << ") of the paper make the 2TSM slow for large errors";
            } else {
                o << "- 2 m off the path: "
                  << fmt("%.2f", o2->best_rms_distance() / std::max(op->best_rms_distance(), 1e-12))
                  << "× PI's. Kanayama's law asks at once for ω_r ≈ K_y·v·2 m = " << fmt("%.0f", ed0)
                  << " rad/s; from that error the paper's sliding phase alone (κ = 0) needs Theorem 1's t_c = "
                  << fmt("%.2f", tc) << " s (x0 = ė^(2−α)/c = " << fmt("%.1f", x0)
                  << "; issue 14 measured 2.8 mm RMS here, 0.097 mm at 20 Nm): "
                  << "its powers < 1 are weaker than linear far from the origin. This study's 2TSM is the fast "
                     "terminal "
                  << "form, ë + γ1 sig(ė)^α + κ1 dz(ė) + γ2 sig(e)^β + κ2 e = 0 with κ1 = " << base.dynamic.kappa1
                  << ", κ2 = " << base.dynamic.kappa2 << ", dead band " << base.dynamic.kappa1_deadband
                  << " (docs/paper-notes.md N4, N7): linear far from the origin, still finite-time near it";
            }
            o << ".\n\n";
        }
    }
    // the explanation of the encoder case, from the first estimator's runs
    const fw::InnerEstimator e0 = kInnerEstimatorNames[0].value;
    const fw::RunMetrics *q = M("quant4096", D::twotsm, e0), *dl = M("delay2ms", D::twotsm, e0),
                         *both = M("encoder", D::twotsm, e0), *ideal = M("circle", D::twotsm, e0);
    if (q && dl && both && ideal) {
        o << "**Why the 2TSM's torque is noisy with encoders (" << kInnerEstimatorNames[0].name << ").** Quantisation, "
          << "not delay: 4096 counts/rev without delay give " << tv(q) << " Nm/s, a 2 ms delay with ideal encoders "
          << tv(dl) << " Nm/s (ideal: " << tv(ideal) << "), both " << tv(both) << " Nm/s. ";
        const CaseResult* qc = find(rs, "quant4096", K, D::twotsm, e0);
        const TvSplit sp =
            qc ? tv_decomposition((fs::path(out_dir) / "cases" / qc->spec.name / "telemetry.csv").string(),
                                  qc->spec.config)
               : TvSplit{};
        if (sp.ok)
            o << "Split into the terms of the law (quant4096, from its full-rate telemetry; TV of each term's wheel "
                 "torques): "
              << "−C⁻¹M γ1 sig(ė)^α " << fmt("%.4g", sp.gamma1) << " Nm/s ("
              << fmt("%.0f", 100.0 * sp.gamma1 / std::max(sp.total, 1e-12)) << " % of the torque's "
              << fmt("%.4g", sp.total) << "), −C⁻¹M γ2 sig(e)^β " << fmt("%.4g", sp.gamma2)
              << ", the model feed-forward C⁻¹M(−M⁻¹V + q̈_r) " << fmt("%.4g", sp.feedforward) << ", u_n "
              << fmt("%.4g", sp.u_n) << " Nm/s. ";
        o << "The drives' PLL velocity from a quantised angle is noisy (measured − command RMS v error "
          << fmt("%.3g", q->rms_ev() * 1e3) << " mm/s against the true " << fmt("%.3g", q->rms(q->ev_true) * 1e3)
          << " mm/s), and that noise enters ė through the power α = " << base.dynamic.alpha
          << ", whose slope α|ė|^(α−1) is unbounded at ė = 0: the smaller the true error, the more the noise is "
             "amplified. "
          << "The ë estimate enters only s, i.e. the sign of u̇_n, whose step is bounded by (k+μ)·dt; it contributes "
             "little. "
          << "A delay alone barely moves the figure. (Before issue 14 this page blamed the q̈ estimate and the "
             "delay.)\n\n";
    }
    return o.str();
}

std::string results_markdown(const AppConfig& base, const std::vector<CaseResult>& rs,
                             const std::vector<std::pair<double, CaseResult>>& sweep, double pi_p, bool figures,
                             const std::string& out_dir) {
    std::ostringstream o;
    o << "# Results: the paper's claim, measured\n\n"
      << "Produced by `ddmr compare` (regenerate with `tools/update-results` whenever a controller changes).\n"
      << "Every case: " << base.duration_s << " s at " << base.rate_hz
      << " Hz in lock-step simulation, the paper robot "
      << "(Table 1, docs/paper-notes.md N2), disturbance ρ = sin(10t) + n, |n| ≤ 0.1 (N8), seed " << base.plant.seed
      << ", metrics after a " << base.cycle.transient_s << " s transient. Torque total variation (TV) is "
      << "Σ|Δτ|/T over both wheels: the chattering figure (N9).\n\n"
      << "Every distance and velocity error below is the robot's, measured on the simulated robot's true state "
      << "(hal::GroundTruth): the true pose against the reference, the true body velocities against the kinematic "
      << "command. The firmware's own view — its odometry's distance and that odometry's error against the truth, its "
      << "measured (drive-estimated) velocity errors — and the true velocities against the trajectory's are in the "
      << "tables' own columns (issue 14).\n\n"
      << "The 2TSM of every case is config/paper.yaml's: the paper's law (γ1 = " << base.dynamic.gamma1
      << ", α = " << base.dynamic.alpha << ", γ2 from Theorem 1)"
      << (base.dynamic.kappa1 > 0.0 || base.dynamic.kappa2 > 0.0
              ? " in its fast terminal form, κ1 = " + fmt("%g", base.dynamic.kappa1) + " on ė beyond a dead band of " +
                    fmt("%g", base.dynamic.kappa1_deadband) + ", κ2 = " + fmt("%g", base.dynamic.kappa2) +
                    " on e (`dynamic.kappa1`, `kappa2`, `kappa1_deadband`; docs/paper-notes.md N7): linear terms "
                    "that give exponential convergence from large errors and vanish against the terminal terms near "
                    "the origin, so finite-time convergence is kept. κ = 0 is the paper's form exactly; before issue "
                    "14 "
                    "it gave 0.0555 mm and 62.14 Nm/s on the paper circle with Kanayama's law"
              : std::string())
      << ".\n\n"
      << "With quantised encoders every law's true distance has a floor that no controller removes: the odometry's "
      << "own error. The drives report floor(angle) (the simulated encoder's counts), so once the wheels turn the "
      << "odometry runs on average half a count behind, R·π/N at the rim ("
      << fmt("%.3g", base.model.wheel_radius_m * M_PI / 4096 * 1e3)
      << " mm at 4096 counts/rev), the `odometry error` column; the distance the firmware itself controls is the "
      << "`odometry's distance` column.\n\n"
      << "The paper's claim (Section 5): its 2TSM controller tracks at least as well as LSM and TSM while its torque "
      << "is continuous and free of chattering.\n\n";

    o << "## Where the claim holds and where it does not\n\n";
    for (fw::KinematicLaw k : kKins) {
        const CaseResult* l = find(rs, "circle", k, fw::DynamicLaw::lsm);
        const CaseResult* t = find(rs, "circle", k, fw::DynamicLaw::tsm);
        const CaseResult* s = find(rs, "circle", k, fw::DynamicLaw::twotsm);
        if (!l || !t || !s) continue;
        const auto& L = l->run.metrics;
        const auto& T = t->run.metrics;
        const auto& S = s->run.metrics;
        o << "**Paper circle, " << to_string(k) << " law.**\n\n";
        o << "- Chattering: 2TSM torque TV " << fmt("%.4g", S.tv_per_s()) << " Nm/s against LSM "
          << fmt("%.4g", L.tv_per_s()) << " and TSM " << fmt("%.4g", T.tv_per_s()) << " Nm/s — "
          << fmt("%.0f", L.tv_per_s() / std::max(S.tv_per_s(), 1e-12)) << "× less than LSM. Continuous, "
          << "chattering-free torque: "
          << verdict(S.tv_per_s() < L.tv_per_s() / 100.0 && S.tv_per_s() < T.tv_per_s() / 100.0) << ".\n";
        o << "- Velocity tracking: RMS ω error 2TSM " << fmt("%.3g", S.best_rms_ew()) << " rad/s, LSM "
          << fmt("%.3g", L.best_rms_ew()) << ", TSM " << fmt("%.3g", T.best_rms_ew()) << "; RMS v error 2TSM "
          << fmt("%.3g", S.best_rms_ev()) << " m/s, LSM " << fmt("%.3g", L.best_rms_ev()) << ", TSM "
          << fmt("%.3g", T.best_rms_ev()) << ". At least as good: "
          << verdict(S.best_rms_ew() <= L.best_rms_ew() && S.best_rms_ew() <= T.best_rms_ew() &&
                     S.best_rms_ev() <= L.best_rms_ev() && S.best_rms_ev() <= T.best_rms_ev())
          << ".\n";
        o << "- Position tracking: RMS distance error 2TSM " << fmt("%.4g", S.best_rms_distance() * 1e3) << " mm, LSM "
          << fmt("%.4g", L.best_rms_distance() * 1e3) << " mm, TSM " << fmt("%.4g", T.best_rms_distance() * 1e3)
          << " mm. At least as good: "
          << verdict(S.best_rms_distance() <= 1.05 * std::min(L.best_rms_distance(), T.best_rms_distance()) + 1e-5)
          << " (within 5 % or 0.01 mm of the better of the two).\n";
        if (k == fw::KinematicLaw::pursuit) {
            const double expected = base.trajectory.circle_speed_m_s / base.kinematic.K_v;
            o << "- The pursuit law (eq. 23) settles v_r/K_v = " << fmt("%.3f", expected)
              << " m behind the reference whatever the inner loop does (docs/paper-notes.md N6): measured "
              << fmt("%.4f", L.best_rms_distance()) << " / " << fmt("%.4f", T.best_rms_distance()) << " / "
              << fmt("%.4f", S.best_rms_distance())
              << " m (LSM / TSM / 2TSM). Its distance error says nothing about the "
              << "inner loop; Figure 8 of the paper cannot separate the controllers for this reason.\n";
        }
        o << "- TSM's singularity (|e|^(−2/5) at e = 0, N7) was guarded on " << T.guard_hits << " of " << T.cycles
          << " cycles: the first-order terminal law lives at its singularity once it has converged.\n\n";
    }
    {
        const CaseResult* nom = find(rs, "circle", fw::KinematicLaw::kanayama, fw::DynamicLaw::twotsm);
        const CaseResult* pay = find(rs, "payload", fw::KinematicLaw::kanayama, fw::DynamicLaw::twotsm);
        const CaseResult* enc = find(rs, "encoder", fw::KinematicLaw::kanayama, fw::DynamicLaw::twotsm);
        const CaseResult* encl = find(rs, "encoder", fw::KinematicLaw::kanayama, fw::DynamicLaw::lsm);
        const CaseResult* pi = find(rs, "circle", fw::KinematicLaw::kanayama, fw::DynamicLaw::pi);
        const CaseResult* encpi = find(rs, "encoder", fw::KinematicLaw::kanayama, fw::DynamicLaw::pi);
        o << "**Beyond the paper (Kanayama law).**\n\n";
        if (nom && pay)
            o << "- Payload +50 % from mid-run, model unchanged: 2TSM RMS distance error "
              << fmt("%.4g", pay->run.metrics.best_rms_distance() * 1e3) << " mm against "
              << fmt("%.4g", nom->run.metrics.best_rms_distance() * 1e3) << " mm nominal ("
              << fmt("%.2f",
                     pay->run.metrics.best_rms_distance() / std::max(nom->run.metrics.best_rms_distance(), 1e-12))
              << "×). Robust to the mismatch: "
              << verdict(pay->run.metrics.best_rms_distance() <= 2.0 * nom->run.metrics.best_rms_distance())
              << " (bound: 2× nominal).\n";
        if (nom && enc && encl)
            o << "- Real sensors (4096 counts/rev, 2 ms feedback delay): 2TSM torque TV rises from "
              << fmt("%.4g", nom->run.metrics.tv_per_s()) << " to " << fmt("%.4g", enc->run.metrics.tv_per_s())
              << " Nm/s: the quantised encoders' velocity noise through −γ1 sig(ė)^α (see below). Still "
              << fmt("%.1f", encl->run.metrics.tv_per_s() / std::max(enc->run.metrics.tv_per_s(), 1e-12))
              << "× below LSM (" << fmt("%.4g", encl->run.metrics.tv_per_s())
              << " Nm/s). The paper's \"chattering free\" is a property of the ideal-sensor simulation; with encoders "
              << "the torque is continuous in law but noisy in practice. Chattering-free on real sensors: "
              << verdict(enc->run.metrics.tv_per_s() < encl->run.metrics.tv_per_s() / 100.0) << ".\n";
        if (nom && pi && encpi)
            o << "- The PI baseline (same cascade and model feed-forward, K_p = " << base.dynamic.pi_kp
              << ", K_i = " << base.dynamic.pi_ki << ") tracks the circle with "
              << fmt("%.4g", pi->run.metrics.best_rms_distance() * 1e3) << " mm RMS and "
              << fmt("%.4g", pi->run.metrics.tv_per_s()) << " Nm/s TV (ideal sensors), "
              << fmt("%.4g", encpi->run.metrics.best_rms_distance() * 1e3) << " mm and "
              << fmt("%.4g", encpi->run.metrics.tv_per_s())
              << " Nm/s with encoders: what a user gets without sliding modes.\n";
        o << "\n";
    }

    o << beyond_markdown(base, rs, out_dir);

    o << "## PI baseline tuning\n\n"
      << "K_p = 2p, K_i = p² (a critically damped double pole at −p on the velocity-error dynamics "
      << "ë + K_p ė + K_i e = M⁻¹ρ). Swept on the paper circle with Kanayama's law, ideal and quantised encoders; "
      << "p = **" << pi_p << "** has the lowest RMS distance error with 4096-count encoders and 2 ms delay, "
      << "the realistic case — a higher p only amplifies the quantisation noise. The study runs the one default "
      << "(`dynamic.pi_kp` = " << base.dynamic.pi_kp << ", `pi_ki` = " << base.dynamic.pi_ki
      << ", fw::DynamicGains, as `ddmr run --controller pi`)"
      << (std::abs(base.dynamic.pi_kp - 2 * pi_p) < 1e-9 && std::abs(base.dynamic.pi_ki - pi_p * pi_p) < 1e-9
              ? ": that p."
              : ": **not the sweep's best p** — the default wants revisiting.")
      << "\n\n"
      << "| p [rad/s] | sensors | RMS dist [mm] | RMS ω_e [mrad/s] | torque TV [Nm/s] |\n|---:|---|---:|---:|---:|\n";
    for (const auto& [p, r] : sweep)
        o << "| " << p << " | " << r.spec.scenario << " | " << fmt("%.4f", r.run.metrics.best_rms_distance() * 1e3)
          << " | " << fmt("%.4f", r.run.metrics.best_rms_ew() * 1e3) << " | " << fmt("%.4g", r.run.metrics.tv_per_s())
          << " |\n";

    if (figures) {
        o << "\n## Figures (paper circle)\n\n"
          << "The paper's Figures 5–9 for this reproduction (pursuit law, as the paper; the Kanayama versions beside "
             "them).\n\n";
        for (const char* k : {"pursuit", "kanayama"}) {
            o << "### " << k << " law\n\n";
            o << "![Fig. 5: torques](figures/fig5_torques_" << k << ".png)\n\n"
              << "![Fig. 6: angular position error](figures/fig6_angle_error_" << k << ".png)\n\n"
              << "![Fig. 7: angular velocity error](figures/fig7_omega_error_" << k << ".png)\n\n"
              << "![Fig. 8: distance to the reference](figures/fig8_distance_" << k << ".png)\n\n"
              << "![Fig. 9: path](figures/fig9_path_" << k << ".png)\n\n";
        }
        o << "### Overview per scenario\n\n";
        for (const char* s : kPaperScenarios) o << "![" << s << "](figures/overview_" << s << ".png)\n\n";
    }
    o << "\n## All cases\n" << metrics_markdown(rs);
    return o.str();
}

void write_text(const fs::path& p, const std::string& s) {
    std::ofstream f(p);
    if (!f) throw std::runtime_error(p.string() + ": cannot write");
    f << s;
}

}  // namespace

int run_compare(const CompareOptions& opt) {
    AppConfig base;
    try {
        base = load_app_config(opt.config_file);
        if (opt.duration_s > 0.0) base.duration_s = opt.duration_s;
        if (base.backend != "sim") throw ConfigError(opt.config_file + ": backend must be sim for compare");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr compare: %s\n", e.what());
        return 2;
    }
    const int jobs = opt.jobs > 0 ? opt.jobs : std::max(1u, std::thread::hardware_concurrency());
    const fs::path out(opt.out_dir);
    fs::create_directories(out / "cases");

    // 1. PI tuning sweep.
    const double ps[] = {5, 10, 20, 40, 80};
    std::vector<CaseSpec> sweep_cases;
    for (double p : ps)
        for (const char* sc : {"circle", "encoder"}) {
            CaseSpec s;
            s.scenario = sc;
            s.dynamic = fw::DynamicLaw::pi;
            s.kinematic = fw::KinematicLaw::kanayama;
            s.name = std::string("pi-sweep-") + sc + "-" + fmt("%g", p);
            s.config = scenario_config(base, sc);
            s.config.dynamic_law = fw::DynamicLaw::pi;
            s.config.kinematic_law = fw::KinematicLaw::kanayama;
            s.config.dynamic.pi_kp = 2 * p;
            s.config.dynamic.pi_ki = p * p;
            s.config.telemetry = false;
            sweep_cases.push_back(s);
        }
    const std::vector<CaseResult> sweep_res = run_cases(sweep_cases, jobs, "PI tuning");
    std::vector<std::pair<double, CaseResult>> sweep;
    double best_p = 10, best = 1e300;
    for (std::size_t i = 0; i < sweep_res.size(); ++i) {
        const double p = ps[i / 2];
        sweep.emplace_back(p, sweep_res[i]);
        if (sweep_res[i].spec.scenario == "encoder" && sweep_res[i].error.empty() &&
            sweep_res[i].run.state != fw::SupervisorState::fault &&
            sweep_res[i].run.metrics.best_rms_distance() < best) {
            best = sweep_res[i].run.metrics.best_rms_distance();
            best_p = p;
        }
    }
    {
        std::ostringstream o;
        o << "p,scenario,kp,ki,rms_distance_m,rms_ew_rad_s,torque_tv_nm_s\n";
        for (const auto& [p, r] : sweep)
            o << p << ',' << r.spec.scenario << ',' << 2 * p << ',' << p * p << ',' << r.run.metrics.best_rms_distance()
              << ',' << r.run.metrics.best_rms_ew() << ',' << r.run.metrics.tv_per_s() << '\n';
        write_text(out / "pi_tuning.csv", o.str());
    }

    // 2. The study.
    std::vector<CaseSpec> cases = make_cases(base);
    for (CaseSpec& c : cases) {
        c.config.out_dir = (out / "cases" / c.name).string();
        // Telemetry for the figures (the paper's scenarios, the first estimator) and for the torque
        // decomposition of the quantised-encoder 2TSM cases (tv_decomposition()); the rest: metrics only.
        const bool first_est = c.estimator == kInnerEstimatorNames[0].value;
        const bool decompose = c.scenario == "quant4096" && c.dynamic == fw::DynamicLaw::twotsm;
        c.config.telemetry = (first_est && is_paper_scenario(c.scenario)) || decompose;
        // Full rate on the paper circle (Figures 5–9 show the LSM switching); overviews decimated.
        c.config.cycle.telemetry_every = c.scenario == "circle" || decompose ? 1 : 20;
    }
    const std::vector<CaseResult> rs = run_cases(cases, jobs, "compare");
    write_text(out / "metrics.csv", metrics_csv(rs));
    write_text(out / "metrics.md", "# Metrics\n" + metrics_markdown(rs));
    int failed = 0;
    for (const CaseResult& r : rs)
        if (!r.error.empty()) {
            std::fprintf(stderr, "ddmr compare: case %s failed: %s\n", r.spec.name.c_str(), r.error.c_str());
            ++failed;
        }

    // 3. Figures (Python + matplotlib; optional).
    bool have_figures = false;
    if (opt.figures) {
        // Debian's interpreter first: python3-matplotlib is installed for it (a python3 earlier on
        // PATH, e.g. a pyenv one, does not see Debian's packages).
        const std::string py = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
        const std::string cmd = py + " '" + opt.plot_script + "' '" + out.string() + "'";
        const int rc = std::system(cmd.c_str());
        if (rc == 0) have_figures = true;
        else if (WIFEXITED(rc) && WEXITSTATUS(rc) == 3)
            std::fprintf(stderr,
                         "ddmr compare: matplotlib is missing: the tables are written, figures are not. "
                         "Install it (tools/setup, or apt-get install python3-matplotlib) and run\n"
                         "  /usr/bin/python3 %s %s\n",
                         opt.plot_script.c_str(), out.string().c_str());
        else std::fprintf(stderr, "ddmr compare: the figure script failed (exit %d)\n", rc);
    }
    write_text(out / "results.md", results_markdown(base, rs, sweep, best_p, have_figures, out.string()));
    std::printf(
        "ddmr compare: %zu cases (%d failed), PI tuned to p = %g; wrote %s/{metrics.csv,metrics.md,results.md%s}\n",
        rs.size(), failed, best_p, out.string().c_str(), have_figures ? ",figures/" : "");
    return failed ? 1 : 0;
}

}  // namespace ddmr::study
