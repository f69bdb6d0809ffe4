"""sixdof-id: inertial-parameter and hinge-wrench identification for serial robots.

The model is Eq. (66) of Cheng et al. (Machines 10:499, 2022) in the consistent
Euler-parameter form of ``SPEC.md`` §3.  Heavy modules are imported lazily; importing this
package is cheap.
"""

__version__ = "0.1.0"
