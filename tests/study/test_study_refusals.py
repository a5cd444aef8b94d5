"""Every parameter form of a study file that cannot be honoured is refused before any task
runs, with one line naming the file, the line and the key (``study.toml:5: ...``).

The inputs are the mistakes a user makes (inverted bounds, a zero sigma, ``inf`` -- valid
TOML --, a float seed, a constraint on a label), not values tailored to the checks."""

from __future__ import annotations

import pytest

from flexgage.design import default_design
from flexgage.errors import DesignError
from flexgage.study import parse_study
from flexgage.study.checks import MAX_VARIANTS

H = "geometry.suspension.hinge_thickness"
SAMPLE = '[study]\nkind = "sample"\nn = 4\n'
MC = '[study]\nkind = "montecarlo"\nn = 8\n'
OPT = '[study]\nkind = "optimize"\nobjective = "pes_sigma_nm"\n'
BOUNDS = f'[parameters."{H}"]\nbounds = [40e-6, 60e-6]\n'


@pytest.fixture(scope="module")
def design():
    return default_design()


CASES = [
    # grids: spacing ends and counts, values of the key's type
    (f'[parameters."{H}"]\nlinspace = [40e-6, inf, 3]', 2, ".linspace = [4e-05, inf, 3]: the ends must be finite"),
    (f'[parameters."{H}"]\nlinspace = [nan, 50e-6, 3]', 2, "the ends must be finite numbers"),
    (f'[parameters."{H}"]\nlogspace = [400, 500, 3]', 2, "gives values that are not finite numbers (inf)"),
    (f'[parameters."{H}"]\nlogspace = [-5, -4, 0]', 2, "expected [start, stop, n] with an integer n >= 1"),
    (f'[parameters."{H}"]\nlinspace = [40e-6, 50e-6, 3.0]', 2, "expected [start, stop, n] with an integer n >= 1"),
    (f'[parameters."{H}"]\ngeomspace = [0, 50e-6, 3]', 2, "geomspace = [0, 5e-05, 3]: the ends must be > 0"),
    (f'[parameters."{H}"]\ngeomspace = [-1e-6, -50e-6, 3]', 2, "the ends must be > 0"),
    (f'[parameters."{H}"]\nlinspace = [40e-6, 50e-6, 100000000]', 2,
     f"100000000 values; a study has at most {MAX_VARIANTS} variants"),
    (f'[parameters."{H}"]\nvalues = []', 2, ".values: expected a non-empty array"),
    (f'[parameters."{H}"]\nvalues = [50e-6, -1e-6]', 1, "the value -1e-06 is impossible"),
    (f'[parameters."{H}"]\nvalues = [inf]', 1, "the value inf is impossible"),
    ('[parameters."modes.count"]\nlinspace = [0, 4, 3]', 1, "the value 0 is impossible: modes.count = 0"),
    ('[parameters."modes.count"]\nvalues = [4.0]', 2, '"modes.count".values: the key is an integer; got 4.0'),
    (f'[parameters."{H}"]\nvalues = [50e-6]\nlinspace = [1, 2, 3]', 1, "give exactly one of values, linspace"),
    (f'# a typo of values\n[parameters."{H}"]\nvalue = [50e-6]', 3,
     f'unknown key parameters."{H}".value for kind = "grid"; allowed are values, linspace'),
    ('[parameters."synthesis.effort_weight"]\nvalues = [1e-6]\n[parameters."modes.count"]\n'
     'linspace = [1, 500, 500]\n[parameters."placement.theta_step_deg"]\nlinspace = [1.0, 10.0, 500]',
     1, f"parameters: the grid has 1 x 500 x 500 = 250000 variants; a study has at most {MAX_VARIANTS}"),
    # samples and optimizations: bounds
    (SAMPLE + f'[parameters."{H}"]\nbounds = [60e-6, 40e-6]', 5, "bounds = [6e-05, 4e-05]: low must be < high"),
    (SAMPLE + f'[parameters."{H}"]\nbounds = [40e-6, 40e-6]', 5, "low must be < high"),
    (SAMPLE + f'[parameters."{H}"]\nbounds = [-40e-6, 40e-6]', 4, "the value -4e-05 is impossible"),
    (SAMPLE + f'[parameters."{H}"]\nbounds = [40e-6, inf]', 5, "must be a finite number"),
    (SAMPLE + f'[parameters."{H}"]\nbounds = [40e-6, 50e-6, 60e-6]', 5, "expected 2 values, got 3"),
    (SAMPLE + f'[parameters."{H}"]\nbounds = [0, 40e-6]\nscale = "log"', 5, 'scale = "log" needs low > 0'),
    (SAMPLE + f'[parameters."{H}"]\nscale = "log"', 4, "bounds = [low, high] is required"),
    (OPT + f'[parameters."{H}"]\nbounds = [-1e-6, 60e-6]', 4, "the value -1e-06 is impossible"),
    (OPT + '[parameters."synthesis.method"]\nbounds = [0, 1]', 4, 'synthesis.method is a str; kind = "optimize" varies numbers'),
    # counts and seeds
    ('[study]\nkind = "sample"\nn = 0\n' + BOUNDS, 3, "study.n = 0: must be an integer >= 1"),
    ('[study]\nkind = "montecarlo"\nn = -3\n' + f'[parameters."{H}"]\ntolerance = 0.03', 3, "study.n = -3: must be an integer >= 1"),
    ('[study]\nkind = "sample"\nn = 4.0\n' + BOUNDS, 3, "study.n = 4.0: expected an integer, got float"),
    ('[study]\nkind = "sample"\n' + BOUNDS, 1, 'study.n is required for kind = "sample"'),
    ('[study]\nkind = "sample"\nn = 200000\n' + BOUNDS, 3,
     f"study.n = 200000 gives 200000 variants; a study has at most {MAX_VARIANTS}"),
    ('[study]\nkind = "sample"\nn = 40000\nsobol_indices = true\n' + BOUNDS, 3, "study.n = 40000 gives 120000 variants"),
    ('[study]\nkind = "sample"\nmethod = "sobol"\nn = 6\n' + BOUNDS, 4, "study.n = 6: the Sobol' sequence needs a power of 2"),
    (SAMPLE + "seed = 1.5\n" + BOUNDS, 4, "study.seed = 1.5: expected an integer, got float"),
    (SAMPLE + 'seed = "1"\n' + BOUNDS, 4, 'study.seed = "1": expected an integer, got string'),
    (SAMPLE + "seed = true\n" + BOUNDS, 4, "study.seed = true: expected an integer, got boolean"),
    (SAMPLE + "seed = -1\n" + BOUNDS, 4, "study.seed = -1: must be >= 0"),
    (OPT + "maxiter = 0\n" + BOUNDS, 4, "study.maxiter = 0: must be an integer >= 1"),
    (OPT + "popsize = 0\n" + BOUNDS, 4, "study.popsize = 0: must be an integer >= 1"),
    (OPT + "maxiter = 100000\n" + BOUNDS, 4, "study.maxiter = 100000 with popsize = 5 gives up to 500005 variants"),
    (OPT + "tol = 0.0\n" + BOUNDS, 4, "study.tol = 0.0: must be > 0"),
    (OPT + 'method = "nelder-mead"\nmax_evaluations = 0\n' + BOUNDS, 5, "study.max_evaluations = 0: must be an integer >= 1"),
    # Monte Carlo distributions
    (MC + f'[parameters."{H}"]\nstd = 0.0', 5, ".std = 0.0: must be > 0"),
    (MC + f'[parameters."{H}"]\nstd = -1e-6', 5, ".std = -1e-06: must be > 0"),
    (MC + f'[parameters."{H}"]\nstd = inf', 5, ".std = inf: must be a finite number"),
    (MC + f'[parameters."{H}"]\nstd = 1e-3', 4, "is impossible: geometry.suspension: suspension parameter 'hinge_thickness'"),
    (MC + f'[parameters."{H}"]\ntolerance = 0.03\nsigmas = 0', 6, ".sigmas = 0: must be > 0"),
    (MC + f'[parameters."{H}"]\ntolerance = 0.03\nsigmas = -3', 6, ".sigmas = -3: must be > 0"),
    (MC + f'[parameters."{H}"]\ntolerance = 0.0', 5, ".tolerance = 0.0: must be > 0"),
    (MC + f'[parameters."{H}"]\ndistribution = "uniform"\ntolerance = 1.5', 4, "is impossible"),
    (MC + f'[parameters."{H}"]\nmean = nan\nstd = 1e-6', 5, ".mean = nan: must be a finite number"),
    (MC + f'[parameters."{H}"]\nmean = "51e-6"\nstd = 1e-6', 5, '.mean = "51e-6": expected a number, got string'),
    (MC + f'[parameters."{H}"]\ndistribution = "truncnorm"\nstd = 1e-6\nlow = 60e-6\nhigh = 40e-6', 4,
     "low = 6e-05 must be < high = 4e-05"),
    (MC + f'[parameters."{H}"]\ndistribution = "truncnorm"\nstd = 1e-6\nlow = -1e-6\nhigh = 60e-6', 4,
     "the value -1e-06 is impossible"),
    (MC + f'[parameters."{H}"]\ndistribution = "truncnorm"\nstd = 1e-6\nlow = 60e-6\nhigh = 70e-6', 4,
     "the mean 5.1e-05 lies outside [low, high] = [6e-05, 7e-05]"),
    (MC + f'[parameters."{H}"]\ndistribution = "truncnorm"\nstd = 1e-6\nlow = 51e-6\nhigh = 51e-6', 4,
     "low = 5.1e-05 must be < high = 5.1e-05"),
    (MC + f'[parameters."{H}"]\ndistribution = "uniform"\nlow = 51e-6\nhigh = 51e-6', 4, "must be < high"),
    (MC + f'[parameters."{H}"]\ndistribution = "uniform"', 4, 'distribution = "uniform" needs low and high'),
    (MC + f'[parameters."{H}"]\nstd = 1e-6\nlow = 1e-6', 4, 'low/high truncate the normal: use distribution = "truncnorm"'),
    (MC + f'[parameters."{H}"]\nstd = 1e-6\ntolerance = 0.03', 4, "tolerance excludes std, low and high"),
    (MC + f'[parameters."{H}"]\ndistribution = "lognormal"\nstd = 1e-6', 5, '"lognormal" is not allowed'),
    (MC + '[parameters."modes.count"]\nstd = 1.0', 4, "modes.count is an integer; tolerances are for continuous keys"),
    # objectives and constraints
    ('[study]\nkind = "optimize"\n' + BOUNDS, 1, 'study.objective is required for kind = "optimize"'),
    ('[study]\nkind = "optimize"\nobjective = "pes_sigma"\n' + BOUNDS, 3, "study.objective: 'pes_sigma' is not an output"),
    ('[study]\nkind = "optimize"\nobjective = "gage_surface"\n' + BOUNDS, 3, "'gage_surface' is a text output (a label), not a number"),
    ('[study]\nkind = "optimize"\nobjective = "pes_sigma_nm"\nthrough = "modes"\n' + BOUNDS, 3,
     'pes_sigma_nm is computed by the synthesis stage; study.through = "modes" stops before it'),
    (OPT + BOUNDS + '[[constraints]]\noutput = "phase_margin"\nmin = 30.0', 7, "constraints[0].output: 'phase_margin' is not an output"),
    (OPT + BOUNDS + '[[constraints]]\noutput = "phase_margin_deg"\nmin = 30.0\n[[constraints]]\noutput = "mode1"\nmax = 3.0',
     10, "constraints[1].output: 'mode1' is a text output"),
    ('[study]\nkind = "optimize"\nobjective = "f_T1_hz"\nthrough = "placement"\n' + BOUNDS + '[[constraints]]\noutput = "f_S1_hz - f_T1_hz"\nmin = 5e3\n'
     '[[constraints]]\noutput = "phase_margin_deg"\nmin = 30.0', 11,
     "constraints[1].output = \"phase_margin_deg\": phase_margin_deg is computed by the synthesis stage"),
    (OPT + BOUNDS + '[[constraints]]\noutput = "phase_margin_deg"', 6, "constraints[0]: give min, max or both"),
    (OPT + BOUNDS + '[[constraints]]\noutput = "phase_margin_deg"\nmin = 40.0\nmax = 30.0', 6, "constraints[0]: min must be <= max"),
    (OPT + BOUNDS + '[[constraints]]\noutput = "phase_margin_deg"\nmin = nan', 8, "constraints[0].min = nan: must be a finite number"),
    (OPT + BOUNDS + '[[constraints]]\noutput = "phase_margin_deg"\nminimum = 30.0', 8,
     "unknown key constraints[0].minimum; allowed are max, min, output"),
    (OPT + BOUNDS + '[constraints]\noutput = "phase_margin_deg"\nmin = 30.0', 6, "constraints: expected an array of tables"),
    ('[study]\nkind = "grid"\n[parameters."modes.count"]\nvalues = [3]\n[[constraints]]\noutput = "f_T1_hz"\nmin = 1.0',
     5, '[[constraints]] is only used by kind = "optimize"'),
]


@pytest.mark.parametrize("text, line, message", CASES, ids=[f"case{i}" for i in range(len(CASES))])
def test_every_parameter_form_is_refused_with_file_line_and_key(design, text, line, message):
    with pytest.raises(DesignError) as e:
        parse_study(text, design, "study.toml")
    msg = str(e.value)
    assert "\n" not in msg
    assert msg.startswith(f"study.toml:{line}: " if line else "study.toml: "), msg
    assert message in msg, msg
    if line:  # the named line is the key's (or its table's) in the file
        shown = text.splitlines()[line - 1]
        assert shown.startswith(("[", "#")) or shown.split("=")[0].strip() in msg, (shown, msg)


def test_a_synthesis_objective_with_synthesis_disabled_is_refused():
    d = default_design()
    from flexgage.design import parse_design

    d = parse_design("[synthesis]\nenabled = false\n")
    with pytest.raises(DesignError, match=r"study.toml:3: study.objective = \"pes_sigma_nm\": "
                                          r"pes_sigma_nm is computed by the synthesis stage; the "
                                          r"design does not run it"):
        parse_study(OPT + BOUNDS, d, "study.toml")
