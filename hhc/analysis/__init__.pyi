# generated from _EXPORTS by `make stubs` (tests/test_stubs.py): do not edit
from hhc.analysis.capacity import Capacity as Capacity
from hhc.analysis.capacity import disturbance_capacity as disturbance_capacity
from hhc.analysis.identify import identify_tmatrix as identify_tmatrix
from hhc.analysis.lti_error import lti_error_report as lti_error_report
from hhc.analysis.lti_error import lti_hhc_spectral_radius as lti_hhc_spectral_radius
from hhc.analysis.thrust import AuthorityMap as AuthorityMap
from hhc.analysis.thrust import BodeData as BodeData
from hhc.analysis.thrust import ThrustAuthority as ThrustAuthority
from hhc.analysis.thrust import authority_map as authority_map
from hhc.analysis.thrust import bode_data as bode_data
from hhc.analysis.thrust import thrust_authority as thrust_authority
from hhc.analysis.thrust import thrust_authority_sweep as thrust_authority_sweep

__all__: list[str]

def __dir__() -> list[str]: ...
