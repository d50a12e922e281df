"""The time grid a package declares: DefaultExperiment and the masters' annotations.

A package's step size comes from, in this order: this project's master annotation
(``org.ehss-cosim.master``, ``ehss:Master stepSize``), the Open Simulation Platform's
(``com.opensimulationplatform``, ``osp:Algorithm/osp:FixedStepAlgorithm baseStepSize``,
which libcosim reads and ``ehss export-ssp`` writes too), else
:data:`DEFAULT_STEP`. ``DefaultExperiment`` gives startTime (default 0 s) and stopTime
(no default: a package without one needs ``--set stop_time=``). The origin of each value
is recorded, so a grid that is refused says where its step came from.
"""

from __future__ import annotations

from lxml import etree

from orchestration.apps.ssp.model import ALGORITHMS, SystemDescription
from orchestration.apps.ssp.package import Package
from orchestration.apps.ssp.xml_names import (
    EHSS_NS,
    MASTER_ANNOTATION_TYPE,
    OSP_ANNOTATION_TYPE,
    OSP_NS,
    SSD_FILE,
    q,
)
from orchestration.errors import UserInputError

#: The communication step [s] of a package that declares none.
DEFAULT_STEP = 1e-3


def _osp_step(pkg: Package, ann: etree._Element) -> float | None:
    algo = ann.find(f"{{{OSP_NS}}}Algorithm/{{{OSP_NS}}}FixedStepAlgorithm")
    if algo is None:
        return None
    return pkg.number(SSD_FILE, algo, "baseStepSize", "osp:FixedStepAlgorithm", unit="s")


def _ehss_master(pkg: Package, master: etree._Element, system: SystemDescription) -> None:
    step = pkg.number(SSD_FILE, master, "stepSize", "ehss:Master", unit="s")
    if step is not None:
        system.step_size, system.step_origin = step, f"the {MASTER_ANNOTATION_TYPE} annotation"
    algorithm = master.get("algorithm", system.algorithm)
    if algorithm not in ALGORITHMS:
        raise UserInputError(f"{pkg.at(SSD_FILE, master, 'ehss:Master')} algorithm: expected "
                             f"one of {', '.join(ALGORITHMS)}, got {algorithm!r}")
    system.algorithm = algorithm
    system.order = master.get("order", "").split()
    system.parameter_set = master.get("parameterSet", system.parameter_set)


def read_experiment(pkg: Package, root: etree._Element, system: SystemDescription) -> None:
    """Set ``system``'s grid, algorithm and order from the SSD root ``root``."""
    system.step_size, system.step_origin = DEFAULT_STEP, ""
    system.stop_time = None
    exp = root.find(q("ssd", "DefaultExperiment"))
    if exp is None:
        return
    start = pkg.number(SSD_FILE, exp, "startTime", "DefaultExperiment", unit="s")
    system.start_time = 0.0 if start is None else start
    system.stop_time = pkg.number(SSD_FILE, exp, "stopTime", "DefaultExperiment", unit="s")
    osp_step, ehss_master = None, None
    for ann in exp.iterfind(f"{q('ssd', 'Annotations')}/{q('ssc', 'Annotation')}"):
        if ann.get("type") == OSP_ANNOTATION_TYPE:
            osp_step = _osp_step(pkg, ann)
        elif ann.get("type") == MASTER_ANNOTATION_TYPE:
            ehss_master = ann.find(f"{{{EHSS_NS}}}Master")
    if osp_step is not None:
        system.step_size = osp_step
        system.step_origin = f"the {OSP_ANNOTATION_TYPE} FixedStepAlgorithm annotation"
    if ehss_master is not None:
        _ehss_master(pkg, ehss_master, system)
