"""The faces of the package: every public name a face exported keeps being importable from
it, and ``tether_jax.<subpackage>`` works without a prior import."""

import importlib

import pytest

FACES = {
    "tether_jax": (
        "ODESolution", "integrate", "require_x64", "set_cpu_threads",
    ),
    "tether_jax.design": (
        "ANGLE_SCALE", "Box", "BurnDesignProblem", "BurnScenario", "DEPLOY_NAMES",
        "DeployDesignProblem", "DeployRun", "Evaluation", "MAX_KNOTS", "MAX_SEGMENTS",
        "OBJECTIVE_DEFINITION", "OptimisationResult", "RampedTow", "SHAPER_NAMES",
        "SmoothInflationChain", "SmoothKinematicLaw", "SmoothTensionLaw", "TENSION_NAMES",
        "TOW_NAMES", "ThrustRamp", "TowDesignProblem", "TowRun", "bending_measure", "burn_end",
        "burn_modes", "burn_objective", "burn_report", "burn_setup", "cap_phase_ramps",
        "chain_deploy_report", "chain_metrics", "chain_problem", "check_design_gradient",
        "check_gradient", "classical_profiles", "closing_speed", "convolve",
        "default_deploy_box", "default_tension_box", "default_tow_box", "deploy_report",
        "deployment_summary", "design_burn", "design_from_law", "design_from_params",
        "design_report", "evaluate_design", "evaluate_profile", "evaluate_with_jacobian",
        "free_box", "free_profile", "free_start", "fuel_fill_sample", "fuel_sample",
        "fuel_statistics", "grid_search", "law_from_design", "law_params", "libration_measure",
        "objective_and_constraints", "optimise", "optimise_with_restarts",
        "oscillation_measure", "pad_profile", "paper_deploy_design", "paper_tension_design",
        "paper_tow_design", "polish", "posicast", "refine_burn", "resimulate",
        "sample_statistics", "shaped_profile", "simulate_ramped", "smooth_step", "soft_min",
        "star_grid", "start_candidates", "tension_design_from_law", "tension_law_from_design",
        "tow_report", "tow_start_design", "verify_deployment", "window_weights", "zv", "zvd",
    ),
    "tether_jax.design.burn": (
        "ANGLE_SCALE", "BurnDesignProblem", "BurnScenario", "MAX_KNOTS", "MAX_SEGMENTS",
        "OBJECTIVE_DEFINITION", "SHAPER_NAMES", "burn_end", "burn_modes", "burn_objective",
        "burn_report", "burn_setup", "cap_phase_ramps", "classical_profiles", "closing_speed",
        "convolve", "design_burn", "evaluate_profile", "free_box", "free_profile", "free_start",
        "fuel_fill_sample", "pad_profile", "polish", "posicast", "refine_burn",
        "sample_statistics", "shaped_profile", "star_grid", "start_candidates",
        "window_weights", "zv", "zvd",
    ),
    "tether_jax.design.deploy": (
        "DeployDesignProblem", "DeployRun", "SCENARIOS", "SmoothInflationChain",
        "bending_measure", "deployment_summary", "design_environment", "libration_measure",
        "verify_deployment",
    ),
    "tether_jax.design.tow": (
        "INITIAL_ANGLES", "PAPER_CASE", "RampedTow", "TOW_DESIGN_MODELS", "TOW_NAMES",
        "ThrustRamp", "TowDesignProblem", "TowRun", "default_tow_box", "fuel_sample",
        "fuel_statistics", "oscillation_measure", "paper_tow_design", "simulate_ramped",
        "smooth_step", "tow_report", "tow_start_design",
    ),
    "tether_jax.environment": (
        "AU", "AbstractAtmosphere", "AbstractGravity", "EARTH_ROTATION_RATE",
        "ExponentialAtmosphere", "GOSTAtmosphere", "GOST_MAX_HEIGHT", "GOST_MIN_HEIGHT",
        "GravityField", "J2Gravity", "KeplerElements", "MU_EARTH", "NoAtmosphere",
        "OrbitalEnvironment", "PiecewiseExponentialAtmosphere", "PointMassGravity",
        "SphericalHarmonicGravity", "WGS84_A", "WGS84_F", "ap_to_kp", "day_of_year",
        "drag_acceleration", "earth_rotation_angle", "ecef_to_eci", "ecef_velocity_from_eci",
        "eci_to_ecef", "egm96", "geodetic_altitude", "geodetic_coordinates", "kepler_to_rv",
        "kp_to_ap", "load_gfc", "orbital_frame", "rv_to_kepler", "sun_direction_eci",
        "sun_direction_mod", "sun_distance", "utc_to_j2000_seconds", "vallado_atmosphere",
    ),
    "tether_jax.lagrangian": (
        "accelerations", "constraint_force", "energy", "generalised_force_residual",
        "linearise", "mass_matrix", "spd_solve",
    ),
    "tether_jax.solve": (
        "ODESolution", "ReplayAdjoint", "SOLVERS", "UnrolledERK", "integrate",
    ),
    "tether_jax.studies": (
        "AbstractDistribution", "Fixed", "LogNormal", "MEMBER", "Normal", "Option",
        "SweepConfig", "SweepConfigError", "SweepMismatchError", "SweepModel", "SweepResult",
        "TruncatedNormal", "Uniform", "distribution_from_dict", "draw", "failed_members",
        "get_model", "grid", "load_config", "load_sweep", "model_names", "parse_config",
        "register_model", "run_config", "run_sweep", "running_proportion", "stack_members",
        "unstack_members", "wilson_interval",
    ),
    "tether_jax.tether": (
        "AbstractDeploymentLaw", "BeadChain", "ChainConfig", "ChainResult", "ChainState",
        "Diagnostics", "FamilyLaw", "KinematicLaw", "LawPhase", "OrbitParams",
        "PAPER_EPOCH_UTC", "SCENARIOS", "TensionLaw", "TetherEnvironment", "TetherSystem",
        "TwoBodyTether", "chain_diagnostics", "check_kinematic_consistency",
        "default_environment", "deploy", "deployment_start", "family_capsule", "insert_bead",
        "paper_deployed", "paper_deployment", "paper_law", "pushed_capsule", "radial_chain",
        "simulate_chain", "solve_tridiagonal",
    ),
    "tether_jax.tow": (
        "AbstractTowModel", "ExactTow", "Linearisation", "MODEL_NAMES", "OrbitTow", "PaperTow",
        "SpatialTow", "SpatialTowResult", "TetherLine", "ThrustProfile", "TowParams",
        "TowResult", "approximate_critical_length", "approximate_stationary_alpha",
        "critical_length", "equilibria", "equilibrium_branch", "generalised_forces",
        "linear_response", "linearise", "make_model", "natural_frequencies", "omega_squared",
        "printed_matrices", "relative_positions", "simulate", "simulate_spatial",
    ),
    "tether_jax.tow.spatial": (
        "ADJOINTS", "BAUMGARTE_RATE", "COMPILER_OPTIONS", "GRAVITIES", "GRAZE_RATE",
        "LINE_BOUNDS", "SpatialTow", "SpatialTowResult", "TETHERS", "TetherLine",
        "quaternion_matrix", "simulate_spatial",
    ),
}


@pytest.mark.parametrize("face", sorted(FACES))
def test_face_exports_its_names(face):
    module = importlib.import_module(face)
    missing = [n for n in FACES[face] if not hasattr(module, n)]
    assert not missing, f"{face} lost {missing}"


@pytest.mark.parametrize("name", ["environment", "tether", "tow", "studies", "design", "solve",
                                  "mechanics", "lagrangian"])
def test_subpackage_on_first_access(name):
    import tether_jax as tj

    assert getattr(tj, name).__name__ == f"tether_jax.{name}"


def test_faces_reexport_the_same_objects():
    """A name re-exported by several faces is one object (no second definition)."""
    import tether_jax as tj

    assert tj.design.ThrustRamp is tj.tow.ThrustRamp
    assert tj.design.burn.zvd is tj.design.zvd
    assert tj.lagrangian.accelerations is tj.mechanics.accelerations
    assert tj.tow.simulate_spatial is tj.tow.spatial.simulate_spatial
