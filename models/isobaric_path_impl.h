#pragma once
/// Definition of models::isobaric_path (models/isobaric_path.h). Include
/// only where the template is instantiated for a new scalar type.
///
/// The branch and memory formulas below are those of LiangKinetics and
/// TanakaKinetics (MODEL.md §1.4–1.5, models/README.md), written once more
/// over a generic scalar, with the same operations in the same order so
/// that the double instantiation reproduces the laws' values bit for bit;
/// tests/test_isobaric_path.cpp checks both against the IDA path. The
/// decisions (clamps, bands, process selection) use value parts only.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "models/event_indicators.h"
#include "models/isobaric_path.h"

namespace smasim::models {

namespace isobaric_detail {

template <class S>
double value_of(const S& s) {
  if constexpr (std::is_arithmetic_v<S>)
    return static_cast<double>(s);
  else
    return s.a;  // ceres::Jet's value part
}

/// The memory fields of KineticsState in the scalar type.
template <class S>
struct Memory {
  S xi_m{1.0}, xi_a{0.0}, xi_hold{1.0}, heating_start{1.0}, cooling_start{1.0};
};

/// The branch formulas and continuity memories of one law over S.
template <class S>
class Branches {
 public:
  Branches(const MaterialConstants<S>& c, KineticsVariant v) : c_(c) {
    // A law added to kinetics_names needs its formulas here too
    // (models/README.md, "Adding a law"); never fall back on another's.
    if (v != KineticsVariant::modified && v != KineticsVariant::original && v != KineticsVariant::tanaka &&
        v != KineticsVariant::tanaka_original)
      throw std::invalid_argument("isobaric_path: no closed-form branches for kinetics \"" +
                                  std::string(to_string(v)) + "\" (models/isobaric_path_impl.h)");
    tanaka_ = v == KineticsVariant::tanaka || v == KineticsVariant::tanaka_original;
    continuous_ = v == KineticsVariant::modified || v == KineticsVariant::tanaka;
    if (tanaka_) {
      // TanakaKinetics: k_A = ln(0.01)/(A_s − A_f), k_M = −ln(0.01)/(M_s − M_f).
      k_a_ = std::log(0.01) / (a_s() - a_f());
      k_m_ = -std::log(0.01) / (m_s() - m_f());
    } else {
      k_a_ = std::numbers::pi / (a_f() - a_s());
      k_m_ = std::numbers::pi / (m_s() - m_f());
    }
  }

  bool continuous() const { return continuous_; }
  S tau_a(const S& t, const S& sigma) const { return t - sigma / c(MaterialConstant::C_A); }
  S tau_m(const S& t, const S& sigma) const { return t - sigma / c(MaterialConstant::C_M); }

  S heating(const S& tau, const S& xi_m) const {
    using std::cos;
    using std::exp;
    if (value_of(tau) <= value_of(a_s())) return xi_m;
    if (tanaka_) return xi_m * exp(-k_a_ * (tau - a_s()));
    if (value_of(tau) >= value_of(a_f())) return S(0.0);
    const S phase = k_a_ * (tau - a_s());
    return 0.5 * xi_m * (1.0 + cos(phase));
  }

  S cooling(const S& tau, const S& xi_a) const {
    using std::cos;
    using std::exp;
    if (value_of(tau) >= value_of(m_s())) return xi_a;
    if (tanaka_) return 1.0 - (1.0 - xi_a) * exp(-k_m_ * (m_s() - tau));
    if (value_of(tau) <= value_of(m_f())) return S(1.0);
    const S phase = k_m_ * (tau - m_f());
    return 0.5 * (1.0 + xi_a) + 0.5 * (1.0 - xi_a) * cos(phase);
  }

  /// ξ_M with heating(τ, ξ_M) = ξ (the continuous laws' reset).
  S heating_memory(const S& xi, const S& tau) const {
    using std::cos;
    using std::exp;
    if (tanaka_) {
      // min(k_A max(τ − A_s, 0), 700): exp(−x) underflows beyond.
      S x = value_of(tau) - value_of(a_s()) > 0.0 ? S(k_a_ * (tau - a_s())) : S(0.0);
      if (value_of(x) > 700.0) x = S(700.0);
      return xi * exp(x);
    }
    const S t = value_of(tau) < value_of(a_s())   ? a_s()
                : value_of(tau) > value_of(a_f()) ? a_f()
                                                  : tau;
    const S denominator = 1.0 + cos(k_a_ * (t - a_s()));
    return value_of(denominator) > 1e-12 ? S(2.0 * xi / denominator) : S(0.0);
  }

  /// ξ_A with cooling(τ, ξ_A) = ξ.
  S cooling_memory(const S& xi, const S& tau) const {
    using std::cos;
    using std::exp;
    if (tanaka_) {
      S x = value_of(m_s()) - value_of(tau) > 0.0 ? S(k_m_ * (m_s() - tau)) : S(0.0);
      if (value_of(x) > 700.0) x = S(700.0);
      return 1.0 - (1.0 - xi) * exp(x);
    }
    const S t = value_of(tau) < value_of(m_f())   ? m_f()
                : value_of(tau) > value_of(m_s()) ? m_s()
                                                  : tau;
    const S cc = cos(k_m_ * (t - m_f()));
    return 1.0 - value_of(cc) > 1e-12 ? S((2.0 * xi - 1.0 - cc) / (1.0 - cc)) : S(1.0);
  }

  S branch(TransformationProcess p, const Memory<S>& mem, const S& t, const S& sigma) const {
    switch (p) {
      case TransformationProcess::martensite_to_austenite: return heating(tau_a(t, sigma), mem.xi_m);
      case TransformationProcess::austenite_to_martensite: return cooling(tau_m(t, sigma), mem.xi_a);
      case TransformationProcess::none: break;
    }
    return mem.xi_hold;
  }

  const S& c(MaterialConstant k) const { return c_[static_cast<std::size_t>(k)]; }

 private:
  const S& a_s() const { return c(MaterialConstant::A_s); }
  const S& a_f() const { return c(MaterialConstant::A_f); }
  const S& m_s() const { return c(MaterialConstant::M_s); }
  const S& m_f() const { return c(MaterialConstant::M_f); }

  const MaterialConstants<S>& c_;
  bool tanaka_ = false, continuous_ = false;
  S k_a_, k_m_;
};

inline bool is_rate_indicator(IndicatorId id) {
  return id == IndicatorId::austenite_direction || id == IndicatorId::martensite_direction ||
         id == IndicatorId::free_heating_rate;
}

}  // namespace isobaric_detail

/// The path, handing each row to `sink(k, ξ_k, ε_k)` (over S) instead of
/// storing it: what a cost function uses to write a long test's strain and
/// Jacobian straight into the solver's arrays. The result's xi and strain
/// are left empty.
template <class S, class RowSink>
IsobaricPath<S> isobaric_path_visit(const IsobaricRows& rows, const PlantParameters& p,
                                    const MaterialConstants<S>& material, KineticsVariant variant,
                                    const InitialPhase& phase, RowSink&& sink) {
  using namespace isobaric_detail;
  using P = TransformationProcess;
  const std::size_t n = rows.time_s.size();
  if (n == 0 || rows.temperature_c.size() != n || rows.sigma_mpa.size() != n)
    throw std::invalid_argument("isobaric_path: time, temperature and stress need the same length >= 1 (got " +
                                std::to_string(rows.time_s.size()) + ", " +
                                std::to_string(rows.temperature_c.size()) + ", " +
                                std::to_string(rows.sigma_mpa.size()) + ")");
  for (std::size_t k = 1; k < n; ++k)
    if (!(rows.time_s[k] > rows.time_s[k - 1]))
      throw std::invalid_argument("isobaric_path: times must increase strictly (row " + std::to_string(k) + ")");

  // Brinson's two fractions and its own constitutive law have no closed
  // form here: the material-point DAE (path "ida") runs it.
  if (variant == KineticsVariant::brinson)
    throw std::invalid_argument(std::string(kIsobaricPathRefusesBrinson));

  // The law makes every decision, on the value parts.
  PlantParameters pv = p;
  for (std::size_t i = 0; i < kMaterialConstantCount; ++i)
    pv.material.*material_constant_fields[i] = value_of(material[i]);
  const auto kinetics = make_kinetics(pv.material, variant);
  const Branches<S> br(material, variant);
  const auto& mv = pv.material;
  const bool original_law = variant == KineticsVariant::original || variant == KineticsVariant::tanaka_original;

  std::vector<IndicatorId> active;
  for (const IndicatorId id : kinetics->indicator_set())
    if (!is_rate_indicator(id)) active.push_back(id);

  IsobaricPath<S> out;

  // All seven indicators at (T, σ) with a segment's rates, as
  // MaterialPointDae::all_indicators (MODEL.md §2: exact rates).
  auto indicators = [&](double t, double sigma, double d_t, double d_sigma) -> IndicatorValues {
    const double ta = kinetics->tau_austenite(t, sigma), tm = kinetics->tau_martensite(t, sigma);
    return {ta - mv.austenite_start_c,
            ta - mv.austenite_finish_c,
            tm - mv.martensite_start_c,
            tm - mv.martensite_finish_c,
            d_t - d_sigma / mv.stress_influence_a_mpa_per_c,
            d_t - d_sigma / mv.stress_influence_m_mpa_per_c,
            d_t};
  };
  // The edge value each band-edge indicator subtracts, and whether it is a τ_A one.
  auto edge = [&](IndicatorId id) -> const S& {
    switch (id) {
      case IndicatorId::austenite_start: return br.c(MaterialConstant::A_s);
      case IndicatorId::austenite_finish: return br.c(MaterialConstant::A_f);
      case IndicatorId::martensite_start: return br.c(MaterialConstant::M_s);
      default: return br.c(MaterialConstant::M_f);
    }
  };
  auto is_austenite = [](IndicatorId id) {
    return id == IndicatorId::austenite_start || id == IndicatorId::austenite_finish;
  };

  // ---- initial state (Kinetics::initial_kinetics, over S) ----
  const double t0 = rows.temperature_c[0], s0 = rows.sigma_mpa[0];
  out.initial = kinetics->initial_kinetics(t0, s0, phase);
  KineticsState state = out.initial.state;
  Memory<S> mem;
  {
    const S ta = br.tau_a(S(t0), S(s0)), tm = br.tau_m(S(t0), S(s0));
    S xi(phase.xi);
    if (phase.rule == InitialPhaseRule::from_cold) xi = br.heating(ta, S(1.0));
    if (phase.rule == InitialPhaseRule::from_hot) xi = br.cooling(tm, S(0.0));
    mem.xi_hold = mem.heating_start = mem.cooling_start = xi;
    if (out.initial.history == InitialHistory::heating) {
      mem.xi_m = phase.rule == InitialPhaseRule::from_cold ? S(1.0) : br.heating_memory(xi, ta);
      mem.heating_start = mem.xi_m;
    } else if (out.initial.history == InitialHistory::cooling) {
      mem.xi_a = phase.rule == InitialPhaseRule::from_hot ? S(0.0) : br.cooling_memory(xi, tm);
      mem.cooling_start = mem.xi_a;
    }
  }

  // One re-evaluation at (T, σ) (MaterialPointDae::reevaluate): the law
  // decides on value parts; the memory it sets is recomputed over S.
  auto reevaluate = [&](double time, const S& temp, const S& sigma, double d_t, double d_sigma,
                        std::span<const Crossing> fired, std::string cause) {
    const S xi_before = br.branch(state.process, mem, temp, sigma);
    const KineticsState before = state;
    KineticsState after = kinetics->reevaluate(before, indicators(value_of(temp), value_of(sigma), d_t, d_sigma),
                                               fired, value_of(xi_before), value_of(temp), value_of(sigma));
    if (original_law && after.thermal_direction != before.thermal_direction) {
      if (after.thermal_direction > 0) mem.heating_start = xi_before;
      if (after.thermal_direction < 0) mem.cooling_start = xi_before;
    }
    if (after.process != before.process) {
      switch (after.process) {
        case P::none: mem.xi_hold = xi_before; break;
        case P::martensite_to_austenite:
          mem.xi_m = br.continuous() ? br.heating_memory(xi_before, br.tau_a(temp, sigma)) : mem.heating_start;
          break;
        case P::austenite_to_martensite:
          mem.xi_a = br.continuous() ? br.cooling_memory(xi_before, br.tau_m(temp, sigma)) : mem.cooling_start;
          break;
      }
    }
    // Keep the law's state on exactly the values the scalar path carries.
    after.xi_m = value_of(mem.xi_m);
    after.xi_a = value_of(mem.xi_a);
    after.xi_hold = value_of(mem.xi_hold);
    after.xi_at_heating_start = value_of(mem.heating_start);
    after.xi_at_cooling_start = value_of(mem.cooling_start);
    state = after;
    const S xi_after = br.branch(state.process, mem, temp, sigma);
    if (DiscreteUpdate u = note_reevaluation(time, std::move(cause), before, state, value_of(xi_before),
                                             value_of(xi_after), active_memory(state));
        u.event)
      log_process_change(out.changes, std::move(*u.event));
  };

  auto slope = [&](std::span<const double> v, std::size_t k) {
    return k + 1 < n ? (v[k + 1] - v[k]) / (rows.time_s[k + 1] - rows.time_s[k]) : 0.0;
  };
  const double sigma0 = p.rig.preload_stress_mpa, t_amb = p.rig.ambient_temperature_c;
  auto record = [&](std::size_t k) {
    const S temp(rows.temperature_c[k]), sigma(rows.sigma_mpa[k]);
    const S xi = br.branch(state.process, mem, temp, sigma);
    // MaterialPointDae::strain: (σ − σ_0 − Ω(ξ − 1) − Θ(T − T_amb))/E, Ω = −ε_L E.
    const S& e = br.c(MaterialConstant::E);
    const S omega = -br.c(MaterialConstant::eps_L) * e;
    const S strain = (sigma - sigma0 - omega * (xi - 1.0) - br.c(MaterialConstant::Theta) * (temp - t_amb)) / e;
    sink(k, xi, strain);
  };

  reevaluate(rows.time_s[0], S(t0), S(s0), slope(rows.temperature_c, 0), slope(rows.sigma_mpa, 0), {}, "start");
  out.start_state = state;
  record(0);

  struct Root {
    double t;  ///< value part of the crossing time
    S t_s;     ///< the crossing time over S
    Crossing crossing;
  };
  std::vector<Root> roots;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double tk = rows.time_s[k], h = rows.time_s[k + 1] - tk;
    const double tempk = rows.temperature_c[k], sigk = rows.sigma_mpa[k];
    const double d_t = slope(rows.temperature_c, k), d_sigma = slope(rows.sigma_mpa, k);
    if (k > 0) reevaluate(tk, S(tempk), S(sigk), d_t, d_sigma, {}, "breakpoint");

    // The band-edge crossings on (t_k, t_{k+1}]: g(t) = τ(t) − edge is
    // linear. SUNDIALS reports a root where g changes sign or reaches 0,
    // never one at the start of an integration (an indicator sitting at 0
    // there is inactive until it moves away), and only in the directions
    // the law passes to the root finder.
    roots.clear();
    for (const IndicatorId id : active) {
      const S& c = br.c(is_austenite(id) ? MaterialConstant::C_A : MaterialConstant::C_M);
      const S g0 = S(tempk) - S(sigk) / c - edge(id);
      const S rate = S(d_t) - S(d_sigma) / c;
      const double g0v = value_of(g0), ratev = value_of(rate);
      const double g1v = g0v + ratev * h;
      const bool crosses = (g0v < 0.0 && g1v >= 0.0) || (g0v > 0.0 && g1v <= 0.0);
      if (!crosses || ratev == 0.0) continue;
      const int direction = ratev > 0.0 ? +1 : -1;
      const int allowed = kinetics->indicator_direction(id);
      if (allowed != 0 && allowed != direction) continue;
      const S t_s = tk - g0 / rate;
      roots.push_back({std::min(value_of(t_s), tk + h), t_s, {id, direction}});
    }
    std::stable_sort(roots.begin(), roots.end(), [](const Root& a, const Root& b) { return a.t < b.t; });
    const double same_time = 1e-12 * std::max(1.0, std::abs(rows.time_s[n - 1]));
    for (std::size_t i = 0; i < roots.size();) {
      std::size_t j = i;
      std::vector<Crossing> fired;
      while (j < roots.size() && roots[j].t - roots[i].t <= same_time) fired.push_back(roots[j++].crossing);
      // In the active set's order, joined by "+", as fired_crossings names them.
      std::string cause;
      for (const IndicatorId id : active)
        for (const Crossing& f : fired)
          if (f.id == id) cause += (cause.empty() ? "" : "+") + std::string(to_string(id));
      const S dt = roots[i].t_s - tk;
      reevaluate(roots[i].t, tempk + d_t * dt, sigk + d_sigma * dt, d_t, d_sigma, fired, std::move(cause));
      out.crossings += j - i;
      i = j;
    }
    record(k + 1);
  }
  return out;
}

template <class S>
IsobaricPath<S> isobaric_path(const IsobaricRows& rows, const PlantParameters& p,
                              const MaterialConstants<S>& material, KineticsVariant variant,
                              const InitialPhase& phase) {
  std::vector<double> xi;
  std::vector<S> strain;
  xi.reserve(rows.time_s.size());
  strain.reserve(rows.time_s.size());
  IsobaricPath<S> out = isobaric_path_visit(rows, p, material, variant, phase,
                                            [&](std::size_t, const S& x, const S& e) {
                                              xi.push_back(isobaric_detail::value_of(x));
                                              strain.push_back(e);
                                            });
  out.xi = std::move(xi);
  out.strain = std::move(strain);
  return out;
}

}  // namespace smasim::models
