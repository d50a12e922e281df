"""XML namespaces of SSP 1.0 and of this project's annotation, shared by writer and reader.

The prefixes matter beyond XML: the ecos engine looks elements up by their literal
prefixed names (``ssd:Component``, ``ssv:Real``...), so packages must use exactly these.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSM_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
#: Namespace of the master settings this project records in a DefaultExperiment annotation.
EHSS_NS = "urn:ehss-cosim:ssp:1"
#: ``type`` of that annotation (reverse domain notation, as SSP asks).
MASTER_ANNOTATION_TYPE = "org.ehss-cosim.master"
#: The Open Simulation Platform's SSP annotation, which libcosim reads in a
#: DefaultExperiment: ``osp:Algorithm/osp:FixedStepAlgorithm`` with ``baseStepSize`` (s) and
#: ``numWorkerThreads`` (0: every FMU is stepped in libcosim's calling thread). libcosim
#: matches the literal ``osp:`` prefix.
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OSP_ANNOTATION_TYPE = "com.opensimulationplatform"

PREFIXES: dict[str, str] = {"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS, "ssm": SSM_NS,
                            "ehss": EHSS_NS, "osp": OSP_NS}
for _prefix, _uri in PREFIXES.items():
    ET.register_namespace(_prefix, _uri)

SSD_FILE = "SystemStructure.ssd"
FMU_MIME = "application/x-fmu-sharedlibrary"
SSV_MIME = "application/x-ssp-parameter-set"


def q(prefix: str, tag: str) -> str:
    """The ElementTree name ``{uri}tag`` of ``prefix:tag``."""
    return f"{{{PREFIXES[prefix]}}}{tag}"
