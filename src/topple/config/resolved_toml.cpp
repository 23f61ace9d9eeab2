// resolved_toml(): the Case back as TOML text, every default written out.
#include <fmt/format.h>

#include "topple/config/load_case.h"
#include "topple/config/toml_reader.h"

namespace topple {

namespace {

using config_detail::degrees_for_radians;
using config_detail::toml_float;
using config_detail::toml_string;

/// Builds the text line by line; each value written so that toml11 reads back the same bits.
class TomlWriter {
  public:
    void section(const std::string& header) { text_ += (text_.empty() ? "" : "\n") + header + "\n"; }
    void comment(const std::string& c) { text_ += "# " + c + "\n"; }
    void real(const std::string& key, double x) { line(key, toml_float(x)); }
    void integer(const std::string& key, long long n) { line(key, fmt::format("{}", n)); }
    void boolean(const std::string& key, bool b) { line(key, b ? "true" : "false"); }
    void string(const std::string& key, const std::string& s) { line(key, toml_string(s)); }
    /// An angle of the structs (radians) as the degrees the case file gives.
    void degrees(const std::string& key, double radians) { real(key, degrees_for_radians(radians)); }
    void vec3(const std::string& key, const Vec3& v) {
        line(key, fmt::format("[{}, {}, {}]", toml_float(v.x), toml_float(v.y), toml_float(v.z)));
    }
    /// An array of floats, "[a, b, ...]".
    void reals(const std::string& key, const std::vector<double>& values) {
        std::string list;
        for (double v : values) list += fmt::format("{}{}", list.empty() ? "" : ", ", toml_float(v));
        line(key, fmt::format("[{}]", list));
    }
    void int3(const std::string& key, const std::array<long long, 3>& v) {
        line(key, fmt::format("[{}, {}, {}]", v[0], v[1], v[2]));
    }
    const std::string& text() const { return text_; }

  private:
    void line(const std::string& key, const std::string& value) { text_ += key + " = " + value + "\n"; }
    std::string text_;
};

const char* damping_name(DampingMode m) {
    switch (m) {
        case DampingMode::critical:
            return "critical";
        case DampingMode::gamma:
            return "gamma";
        default:
            return "none";
    }
}

void write_fragments(TomlWriter& w, const Case& c) {
    if (c.includes.empty()) return;
    w.comment("merged from its fragments (the case overrides them; this text needs none of them):");
    for (const std::string& f : c.includes) w.comment("  " + toml_string(f));
}

std::string resolved_calibration(const Case& c, TomlWriter& w) {
    w.section("[run]");
    w.string("name", c.run.name);
    w.integer("seed", static_cast<long long>(c.run.seed));
    w.integer("threads", c.run.threads);

    const CalibrationSection& k = c.calibration;
    w.section("[calibration]");
    // Absolute paths, so that the text loads from wherever it is saved.
    if (k.target == CalibrationSection::Target::joint) {
        w.comment("written as " + toml_string(k.direct_shear_case) + " in the case file");
        w.string("direct_shear_case", k.direct_shear_case_resolved);
        w.real("joint_friction_angle", k.joint_friction_angle_deg);
        w.real("joint_cohesion", k.joint_cohesion);
        w.integer("direct_shear_specimens", k.direct_shear_specimens);
    } else {
        w.comment("written as " + toml_string(k.ucs_case) + " in the case file");
        w.string("ucs_case", k.ucs_case_resolved);
        if (k.direct_tension()) {
            w.comment("written as " + toml_string(k.tension_case) + " in the case file");
            w.string("tension_case", k.tension_case_resolved);
        } else {
            w.comment("written as " + toml_string(k.brazilian_case) + " in the case file");
            w.string("brazilian_case", k.brazilian_case_resolved);
        }
        w.real("young_modulus", k.young_modulus);
        w.real("poisson_ratio", k.poisson_ratio);
        w.real("ucs", k.ucs);
        w.real("tensile_strength", k.tensile_strength);
        w.integer("ucs_specimens", k.ucs_specimens);
        if (k.direct_tension())
            w.integer("tension_specimens", k.tension_specimens);
        else
            w.integer("brazilian_specimens", k.brazilian_specimens);
    }
    w.real("tolerance", k.tolerance);
    w.integer("max_iterations", k.max_iterations);
    return w.text();
}

}  // namespace

std::string resolved_toml(const Case& c) {
    TomlWriter w;
    w.comment("Topple case " + toml_string(c.file) +
              ", resolved: every key with its value, defaults included (docs/CASES.md).");
    write_fragments(w, c);
    if (c.calibration.enabled) return resolved_calibration(c, w);
    const bool lab = c.lab.test != LabTest::none;

    w.section("[run]");
    w.string("name", c.run.name);
    w.integer("steps", c.run.steps);
    w.integer("seed", static_cast<long long>(c.run.seed));
    w.integer("threads", c.run.threads);

    if (lab) {
        const LabSection& l = c.lab;
        w.section("[lab]");
        w.string("test", lab_test_name(l.test));
        const bool shear = l.test == LabTest::direct_shear;
        if (l.test != LabTest::brazilian && !shear)
            w.string("shape", l.shape == SpecimenShape::prism ? "prism" : "cylinder");
        w.real("width", l.width);
        w.real("height", l.height);
        if (l.test == LabTest::tension || shear) w.real("grip_length", l.grip_length);
        w.real("platen_velocity", l.platen_velocity);
        if (l.test == LabTest::ucs || l.test == LabTest::brazilian) w.real("platen_friction", l.platen_friction);
        if (l.is_prism()) w.real("depth", l.depth);
        if (shear) {
            w.reals("normal_stresses", l.normal_stresses);
            w.real("shear_travel", l.shear_travel);
        } else {
            w.real("stop_fraction", l.stop_fraction);
            w.real("max_strain", l.max_strain);
        }
        // The domain, the particles' region and the walls follow from [lab]: writing them would be refused.
        w.comment(fmt::format("specimen box [0, 0, 0] to {}, domain {} to {}: made from width/height",
                              config_detail::format_vec3(c.particles.region_max),
                              config_detail::format_vec3(c.domain.min), config_detail::format_vec3(c.domain.max)));
    } else if (c.slope.enabled) {
        const SlopeSection& sl = c.slope;
        w.section("[slope]");
        w.real("height", sl.height);
        w.degrees("face_angle", sl.face_angle);
        w.real("crest_length", sl.crest_length);
        w.real("toe_apron", sl.toe_apron);
        w.real("base_thickness", sl.base_thickness);
        w.string("base", sl.base == SlopeBase::bonded ? "bonded" : "rigid");
        if (sl.base == SlopeBase::bonded) w.real("fixed_thickness", sl.fixed_thickness);
        w.real("thickness", sl.thickness);
        w.real("bulk_density", sl.bulk_density);
        w.boolean("joints_through_toe", sl.joints_through_toe);
        w.real("gauge_radius", sl.gauge_radius);
        w.real("equilibrium_ratio", sl.equilibrium_ratio);
        w.integer("equilibrium_cycles", sl.equilibrium_cycles);
        if (c.fluid.enabled) {
            w.real("flow_steady_tolerance", sl.flow_steady_tolerance);
            w.real("flow_max_time", sl.flow_max_time);
        }
        w.comment(fmt::format("block [0, 0, 0] to {}, domain {} to {}, walls: made from the slope",
                              config_detail::format_vec3(c.particles.region_max),
                              config_detail::format_vec3(c.domain.min), config_detail::format_vec3(c.domain.max)));
        const GravityIncreaseSection& g = c.gravity_increase;
        w.section("[gravity_increase]");
        w.real("g0", g.g0);
        w.real("g_start", g.g_start);
        w.real("g_step", g.g_step);
        w.real("g_max", g.g_max);
        w.integer("stage_cycles", g.stage_cycles);
        w.integer("cycle_cap", g.cycle_cap);
        w.boolean("early_stop", g.early_stop);
        w.integer("early_stop_cycles", g.early_stop_cycles);
        w.real("early_stop_crest_fraction", g.early_stop_crest_fraction);
    } else {
        w.section("[domain]");
        w.vec3("min", c.domain.min);
        w.vec3("max", c.domain.max);
    }

    for (const Material& m : c.materials) {
        w.section("[materials." + m.name + "]");
        w.real("density", m.density);
    }

    const ParticlesSection& p = c.particles;
    w.section("[particles]");
    if (p.source == ParticleSource::csv) {
        w.string("source", "csv");
        w.string("material", p.material);
        // The absolute path, so that the text loads from wherever it is saved (a run folder included).
        w.comment(fmt::format("written as {} in the case file; {} particles", toml_string(p.file), p.initial.size()));
        w.string("file", p.file_resolved);
    } else {
        w.string("source", "generate");
        w.string("material", p.material);
        const bool deposition = p.method == PackingMethod::deposition;
        w.string("method", deposition ? "deposition" : "radius_expansion");
        w.real("radius_min", p.radius_min);
        w.real("radius_max", p.radius_max);
        if (!lab && !c.slope.enabled) {
            w.vec3("region_min", p.region_min);
            w.vec3("region_max", p.region_max);
        }
        if (deposition) {
            w.integer("count", p.count);
        } else {
            w.real("porosity", p.porosity);
        }
    }

    const ContactSection& k = c.contact;
    w.section("[contact]");
    w.string("model", k.model);
    if (k.stiffness == StiffnessMode::direct) {
        w.real("kn", k.kn);
        w.real("ks", k.ks);
    } else {
        w.real("emod", k.emod);
        w.real("kratio", k.kratio);
    }
    w.real("friction", k.friction);
    w.string("damping_mode", damping_name(k.damping_mode));
    if (k.damping_mode != DampingMode::none) {
        w.real("damping_normal", k.damping_normal);
        w.real("damping_shear", k.damping_shear);
    }
    w.boolean("dashpot_tension", k.dashpot_tension);
    w.real("rolling_friction", k.rolling_friction);

    for (const WallSpec& wall : c.walls) {
        w.section("[[walls]]");
        w.string("name", wall.name);
        if (wall.type == WallType::plane) {
            w.string("type", "plane");
            w.vec3("point", wall.point);
            w.vec3("normal", wall.normal);
        } else {
            w.string("type", "box");
            w.vec3("min", wall.min);
            w.vec3("max", wall.max);
        }
        if (wall.servo_area > 0) {
            w.real("servo_stress", wall.servo_stress);
            w.real("servo_area", wall.servo_area);
            w.real("servo_gain", wall.servo_gain);
            w.real("servo_max_speed", wall.servo_max_speed);
        } else {
            w.vec3("velocity", wall.velocity);
        }
        if (wall.friction >= 0) {
            w.real("friction", wall.friction);
        } else {
            w.comment("friction: as [contact] friction (" + toml_float(k.friction) + ")");
        }
        if (wall.rolling_friction >= 0) {
            w.real("rolling_friction", wall.rolling_friction);
        } else {
            w.comment("rolling_friction: as [contact] rolling_friction (" + toml_float(k.rolling_friction) + ")");
        }
    }

    for (const FixedRegion& f : c.fixed) {
        w.section("[[fixed]]");
        w.vec3("min", f.min);
        w.vec3("max", f.max);
    }
    if (c.repose.enabled) {
        w.section("[repose]");
        w.real("bin_width", c.repose.bin_width);
        w.real("fit_low", c.repose.fit_low);
        w.real("fit_high", c.repose.fit_high);
        w.integer("sectors", c.repose.sectors);
    }

    if (c.bonds.enabled) {
        const BondsSection& b = c.bonds;
        w.section("[bonds]");
        w.real("gap_ratio", b.gap_ratio);
        w.real("radius_multiplier", b.radius_multiplier);
        w.real("emod", b.emod);
        w.real("kratio", b.kratio);
        w.real("tensile_strength", b.tensile_strength);
        w.real("tensile_strength_sd", b.tensile_strength_sd);
        w.real("cohesion", b.cohesion);
        w.real("cohesion_sd", b.cohesion_sd);
        w.degrees("friction_angle", b.friction_angle);
        w.real("moment_contribution", b.moment_contribution);
    }

    for (const JointSetSpec& j : c.joints) {
        w.section("[[joints]]");
        w.string("name", j.name);
        w.degrees("dip", j.dip);
        w.degrees("dip_direction", j.dip_direction);
        w.real("spacing", j.spacing);
        w.real("offset", j.offset);
        w.real("kn", j.kn);
        w.real("ks", j.ks);
        w.degrees("friction_angle", j.friction_angle);
        w.degrees("dilation_angle", j.dilation_angle);
        w.real("radius_multiplier", j.radius_multiplier);
        w.boolean("bonded", j.bonded);
        if (j.bonded) {
            w.real("tensile_strength", j.tensile_strength);
            w.real("cohesion", j.cohesion);
            w.degrees("bonded_friction_angle", j.bonded_friction_angle);
        }
    }

    const DemSection& d = c.dem;
    w.section("[dem]");
    if (d.timestep_auto) {
        w.string("timestep", "auto");
    } else {
        w.real("timestep", d.timestep);
    }
    w.real("safety_factor", d.safety_factor);
    w.real("local_damping", d.local_damping);
    if (c.slope.enabled) {
        w.comment("gravity: set by [gravity_increase] (g_start * g0, downward)");
    } else {
        w.vec3("gravity", d.gravity);
    }
    w.real("skin", d.skin);
    w.real("max_overlap", d.max_overlap);

    const OutputSection& o = c.output;
    w.section("[output]");
    w.integer("series_every", o.series_every);
    w.integer("snapshot_every", o.snapshot_every);
    w.integer("checkpoint_every", o.checkpoint_every);
    w.real("progress_seconds", o.progress_seconds);
    w.boolean("plots", o.plots);

    if (c.fluid.enabled) {
        const FluidSection& f = c.fluid;
        w.section("[fluid]");
        w.real("density", f.density);
        w.real("viscosity", f.viscosity);
        w.string("formulation", f.formulation == FluidFormulation::model_a ? "A" : "B");
        w.string("drag", drag_law_name(f.drag));
        static const char* const advections[] = {"hybrid", "central", "upwind"};
        w.string("advection", advections[static_cast<int>(f.advection)]);
        w.vec3("min", f.min);
        w.vec3("max", f.max);
        w.int3("cells", f.cells);
        w.integer("coupling_interval", f.coupling_interval);
        w.real("max_courant", f.max_courant);
        w.real("void_fraction_min", f.void_fraction_min);
        w.reals("pressure_planes", {f.pressure_plane_low, f.pressure_plane_high});
        w.real("pressure_tolerance", f.pressure_tolerance);
        w.integer("pressure_max_iterations", f.pressure_max_iterations);
        w.string("pressure_preconditioner", f.pressure_jacobi ? "jacobi" : "incomplete_cholesky");
        static const char* const types[] = {"wall", "slip", "velocity_inlet", "pressure_outlet", "zero_gradient"};
        for (int k = 0; k < 6; ++k) {
            const FluidBoundarySpec& b = f.boundary[static_cast<std::size_t>(k)];
            w.section(fmt::format("[fluid.boundary.{}]", kFluidFaceNames[k]));
            w.string("type", types[static_cast<int>(b.type)]);
            if (b.type == FluidBoundaryType::velocity_inlet) {
                w.real("velocity", b.velocity);
                w.real("ramp_time", b.ramp_time);
            } else if (b.type == FluidBoundaryType::pressure_outlet) {
                w.real("pressure", b.pressure);
            }
        }
    }
    if (c.ergun.enabled) {
        const ErgunSection& e = c.ergun;
        w.section("[ergun]");
        w.reals("velocities", e.velocities);
        w.reals("planes", {e.plane_low, e.plane_high});
        w.real("steady_tolerance", e.steady_tolerance);
        w.real("max_time", e.max_time);
    }
    return w.text();
}

}  // namespace topple
