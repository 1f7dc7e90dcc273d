"""Type stubs of endoplan (the extension module endoplan._endoplan, re-exported).

The parameter lists of ``plan`` and ``sweep`` are generated from the core's parameter declaration
(``python python/tools/stubs.py``); the tests check that they agree with it and with the module.
"""

import os
from typing import Any, Dict, Iterator, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
has_recorder: bool
"""Whether this build has the recorder (the cargo feature ``rrd``): ``save_rrd``, ``to_rrd`` and
``show`` need it."""

Size = Union[int, Literal["auto"]]
"""A notebook viewer's width or height: pixels, or "auto"."""

ArrayLike1 = Union[Sequence[float], npt.NDArray[np.floating[Any]]]
"""Any 1-D sequence of numbers or 1-D NumPy array."""

Runs = Union[str, Sequence[str]]
"""The runs of ``--algorithm``: ("pinv", "dc"), "pinv,dc+guard", ("dc-restricted",), "both", …"""

Damping = Union[str, float]
"""``"none"``, ``"adaptive"``, ``"adaptive:EPS:MU_MAX"`` or a damping factor μ."""

def systems() -> List[Dict[str, Any]]:
    """The registered systems, in the order ``endoplan systems`` lists them: for each a dict with
    its ``key`` (the ``system=`` word), ``name``, the names of its ``state``, ``controls`` and
    ``output`` coordinates, its default problem (``q0``, ``target``, ``horizon``), what it
    watches (``watched`` in words; ``watch``: the set's ``name``, what its ``margin`` measures and
    its two crossing ``kinds`` as (label, name), or None) and the ``source`` of its equations."""

def defaults() -> Dict[str, Any]:
    """Every default of ``plan`` and ``sweep``, from the core's one source (the CLI's flags read
    the same)."""

class Run:
    """One run of a plan: how it ended, its final λ and path, and its histories per iteration.

    The scalar attributes are the CLI's ``--json`` run object's (``to_dict()`` gives that
    object); the histories have one entry per iterate λ_0, λ_1, … the planner evaluated
    (``iterations + 1`` for a run that converged or reached the cap)."""

    @property
    def name(self) -> str:
        """The run as ``runs`` names it ("pinv", "dc+guard", …)."""
    @property
    def algorithm(self) -> str:
        """"pinv" or "dc"."""
    @property
    def variant(self) -> str:
        """"l2", "euclidean", "projected" or "restricted"."""
    @property
    def pole_guard(self) -> bool:
        """Whether the pole guard was on."""
    @property
    def status(self) -> str:
        """"converged", "not_converged" or "failed"."""
    @property
    def converged(self) -> bool:
        """Whether ‖e‖ < tol was reached."""
    @property
    def reason(self) -> Optional[str]:
        """Why it failed or stopped early (None when it converged)."""
    @property
    def reason_kind(self) -> Optional[str]:
        """The reason's kind ("iteration_cap", "singular_mobility", "ends_on_watched_set", …)."""
    @property
    def theta_star(self) -> Optional[float]:
        """θ* where the flow ended on the watched set (reason_kind "ends_on_watched_set"), else None."""
    @property
    def events(self) -> List[Dict[str, Any]]:
        """The flow's located events, in θ order (the CLI JSON's event objects)."""
    @property
    def resolved(self) -> Optional[bool]:
        """check_resolution=True: whether the run solved again at a tighter θ-step has its outcome class."""
    @property
    def resolution(self) -> Optional[Dict[str, Any]]:
        """check_resolution=True: the second solve's outcome (the CLI JSON's "resolution" object)."""
    @property
    def iterations(self) -> int:
        """Updates applied."""
    @property
    def final_error(self) -> Optional[float]:
        """‖e‖ at the last evaluated λ."""
    @property
    def final_error_vector(self) -> npt.NDArray[np.float64]:
        """e = K(λ) − y_d at the last evaluated λ, shape (r,)."""
    @property
    def lambda_(self) -> npt.NDArray[np.float64]:
        """The last evaluated λ, shape (s,) with s = m(2h + 1)."""
    @property
    def error_history(self) -> npt.NDArray[np.float64]:
        """‖e_k‖ per iterate."""
    @property
    def margin_history(self) -> npt.NDArray[np.float64]:
        """The smallest |m| of the watched margin along each iterate's path (NaN when nothing is
        watched)."""
    @property
    def sigma_min_history(self) -> npt.NDArray[np.float64]:
        """The smallest singular value of J(λ_k) per iterate."""
    @property
    def step_history(self) -> npt.NDArray[np.float64]:
        """‖λ_{k+1} − λ_k‖ per iterate (NaN where no step was taken)."""
    @property
    def crossings_history(self) -> npt.NDArray[np.int64]:
        """The number of crossings of the watched set on each iterate's path."""
    @property
    def crossings(self) -> List[Tuple[float, float, float, str]]:
        """The crossings of the final path as (t, x, y, label)."""
    @property
    def min_margin(self) -> Optional[float]:
        """Smallest |m| along the final path."""
    @property
    def min_margin_all(self) -> Optional[float]:
        """Smallest |m| over every iterate's path."""
    @property
    def iterates_crossing(self) -> int:
        """How many iterates had a path that crossed the watched set."""
    @property
    def rejected_steps(self) -> int:
        """Candidate steps the pole guard rejected."""
    @property
    def theta_step(self) -> str:
        """How θ was stepped: "fixed" or "adaptive"."""
    @property
    def accepted_steps(self) -> int:
        """Accepted θ-steps (= iterations)."""
    @property
    def error_rejections(self) -> int:
        """Candidates rejected by the adaptive step's error test."""
    @property
    def crossing_rejections(self) -> int:
        """Candidates rejected because their path crossed the watched set (pole guard)."""
    @property
    def undefined_rejections(self) -> int:
        """Candidates rejected because the step was undefined there."""
    @property
    def k_evaluations(self) -> int:
        """Evaluations of K (forward passes), λ0's included."""
    @property
    def j_evaluations(self) -> int:
        """Evaluations of J (backward passes), λ0's included."""
    @property
    def theta_reached(self) -> float:
        """θ reached: the sum of the accepted steps' Δθ."""
    @property
    def delta_theta(self) -> npt.NDArray[np.float64]:
        """Δθ of every accepted step (step k leaves λ_k)."""
    @property
    def path_length(self) -> float:
        """Length of the final ground path."""
    @property
    def control_energy(self) -> float:
        """∫|u|² dt of the final controls."""
    @property
    def wall_time_s(self) -> float:
        """Planning time in seconds."""
    def trajectory(
        self, samples: Optional[int] = None
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The final path: times t, shape (K,), and states q, shape (K, n). Without ``samples``
        the planner's RK4 nodes (K = steps + 1); with ``samples``, K evenly spaced times from 0 to
        T, cubic Hermite between the nodes (exact on them)."""
    def to_dict(self) -> Dict[str, Any]:
        """The run as the CLI's ``--json`` writes it (the same keys and numbers)."""

class Plan:
    """The result of ``plan``: the problem and one ``Run`` per requested run, in order. Index it by
    position or run name (``result["dc"]``)."""

    @property
    def runs(self) -> List[Run]:
        """The runs, in the order of ``runs``."""
    @property
    def problem(self) -> Dict[str, Any]:
        """The problem's parameters as the CLI's ``--json`` writes them."""
    @property
    def system(self) -> str:
        """The system's key."""
    def to_dict(self) -> Dict[str, Any]:
        """The CLI's ``--json`` document: {"problem": …, "runs": [...]}."""
    def table(self) -> str:
        """The CLI's tables for people."""
    def save_rrd(self, path: Union[str, os.PathLike[str]]) -> None:
        """Writes the Rerun recording of every iteration of every run, as ``endoplan --save path``
        writes it (the plan is solved again with the recorder attached). Needs the recorder."""
    def to_rrd(self) -> bytes:
        """The recording ``save_rrd`` writes, as bytes."""
    def show(self, width: Optional[Size] = None, height: Optional[Size] = None) -> None:
        """Shows the recording inline in Jupyter with Rerun's notebook viewer
        (``pip install "rerun-sdk[notebook]==0.36.3"``)."""
    def __len__(self) -> int: ...
    def __getitem__(self, key: Union[int, str]) -> Run: ...
    def __iter__(self) -> Iterator[Run]: ...

class Sweep:
    """The result of ``sweep``."""

    @property
    def rows(self) -> Dict[str, npt.NDArray[Any]]:
        """One entry per problem and run, the columns of ``endoplan sweep --csv``, as equal-length
        arrays: ``pandas.DataFrame(result.rows)``."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The CLI's JSON summary: per run the counts, success rate, crossing shares, medians;
        and the problems where the runs disagree."""
    @property
    def problems(self) -> int:
        """Problems solved."""
    @property
    def threads(self) -> int:
        """Worker threads that solved them."""
    @property
    def elapsed_s(self) -> float:
        """Wall time of the whole set in seconds."""
    def table(self) -> str:
        """The CLI's summary table."""
    def save_rrd(self, path: Union[str, os.PathLike[str]]) -> None:
        """Writes the sweep's Rerun recording, as ``endoplan sweep --save path`` writes it. Needs
        the recorder."""
    def to_rrd(self) -> bytes:
        """The recording ``save_rrd`` writes, as bytes."""
    def show(self, width: Optional[Size] = None, height: Optional[Size] = None) -> None:
        """Shows the recording inline in Jupyter with Rerun's notebook viewer."""

def plan(
    # BEGIN generated from the parameter declaration: python python/tools/stubs.py
    system: str = "ball",
    *,
    runs: Runs = ("pinv", "dc"),
    pole_guard: bool = False,
    pole_kappa: float = 1.0,
    damping: Damping = "none",
    target: Optional[ArrayLike1] = None,
    q0: Optional[ArrayLike1] = None,
    horizon: Optional[float] = None,
    harmonics: int = 2,
    steps: int = 1000,
    gamma: float = 0.02,
    tol: float = 0.0001,
    max_iter: int = 20000,
    pinv: str = "l2",
    dc: str = "projected",
    lambda0: Optional[ArrayLike1] = None,
    theta_step: str = "fixed",
    check_resolution: bool = False,
    plan: Optional[str] = None,
    # END generated
) -> Plan:
    """Plans a motion: solves one problem with every requested run, exactly as the CLI's single
    run does (``endoplan --json`` with the same flags gives the same numbers), with the GIL
    released.

    The parameters mirror the CLI's flags (``runs`` is ``--algorithm``, ``max_iter`` is
    ``--max-iter``, …) with the same defaults; ``target``, ``q0`` and ``horizon`` default to the
    system's. A bad value raises ``ValueError`` with the CLI's message. Ctrl-C on the main thread
    raises ``KeyboardInterrupt`` after the current iteration."""

def sweep(
    # BEGIN generated from the parameter declaration: python python/tools/stubs.py
    system: str = "ball",
    *,
    grid: Optional[str] = None,
    random: Optional[int] = None,
    seed: int = 0,
    box: Optional[str] = None,
    horizons: Optional[ArrayLike1] = None,
    threads: Optional[int] = None,
    runs: Runs = ("pinv", "dc"),
    pole_guard: bool = False,
    pole_kappa: float = 1.0,
    damping: Damping = "none",
    target: Optional[ArrayLike1] = None,
    q0: Optional[ArrayLike1] = None,
    horizon: Optional[float] = None,
    harmonics: int = 2,
    steps: int = 1000,
    gamma: float = 0.02,
    tol: float = 0.0001,
    max_iter: int = 20000,
    pinv: str = "l2",
    dc: str = "projected",
    lambda0: Optional[ArrayLike1] = None,
    theta_step: str = "fixed",
    check_resolution: bool = False,
    plan: Optional[str] = None,
    # END generated
) -> Sweep:
    """Solves many problems, exactly as ``endoplan sweep`` does: a ``grid`` of targets
    ("A0:A1:NA,B0:B1:NB[,…]" over the output's coordinates) and/or ``random`` targets drawn from
    ``box`` with ``seed``, each for every horizon of ``horizons``, every problem with every run, in
    parallel on ``threads`` workers, with the GIL released. Without ``grid`` and ``random``, the
    CLI's default grid (``defaults()["grid"]``)."""
