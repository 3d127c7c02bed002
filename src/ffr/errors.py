"""The library's error types: one hierarchy, so a caller can catch what it can handle.

``FfrError`` is the root. Its two branches say whose fault an error is:

* ``InputError`` (also a ``ValueError``): something a user wrote or passed is not allowed, a
  parameter or model file, a key, a value, a call argument. The message names the file or
  parameter, the value and what is allowed. Command-line tools print it as one line and exit 2.
* ``RunError`` (also a ``RuntimeError``): a run that started failed on the way: Newton did not
  converge, the hub spun past the divergence limit.

Each module raises the most specific class below; none defines its own.
"""
from __future__ import annotations


class FfrError(Exception):
    """Root of every error the ffr library raises on purpose."""


class InputError(FfrError, ValueError):
    """An input (file, parameter, call argument) is not allowed; the message says what is."""


class ParameterError(InputError):
    """A scenario parameter value (or name) is not allowed; the message names it and what is allowed."""


class ScenarioError(ParameterError):
    """A scenario parameter file, or a parameter in it, is not allowed; the message says why."""


class ModelError(InputError):
    """The model description is inconsistent; the message names the item and the allowed values."""


class ModelFileError(ModelError):
    """A model file (or a name that should resolve to one) is missing, malformed or inconsistent."""


class SectionError(ModelError):
    """A beam section property is missing, non-finite or out of its physical range."""


class ElementError(ModelError):
    """An element length or orientation cannot define a beam element."""


class MeshError(ModelError):
    """Node, element, section or orientation data do not define a valid beam mesh."""


class CraigBamptonError(ModelError):
    """Inputs to a Craig-Bampton reduction or eigen-analysis are inconsistent."""


class TimeFunctionError(ModelError):
    """A time function was given an unknown kind or a bad parameter."""


class QuaternionError(InputError):
    """A quaternion argument has the wrong shape or a (near) zero norm."""


class GuidanceError(InputError):
    """A guidance parameter or query is outside what is allowed."""


class SaturationError(InputError):
    """A torque limit or torque argument is outside what is allowed."""


class ControlLawError(InputError):
    """A control-law parameter or input is outside what is allowed."""


class PlantError(InputError):
    """A torque or a duration given to the plant is not acceptable."""


class RigidPlantError(PlantError):
    """A rigid-plant parameter or call argument is outside what is allowed."""


class SensorModelError(InputError):
    """A sensor-model parameter is outside what is allowed."""


class ClosedLoopError(InputError):
    """A closed-loop argument is outside what is allowed."""


class CampaignError(InputError):
    """A campaign option is not allowed; the message names it, its value and what is allowed."""


class RunError(FfrError, RuntimeError):
    """A run that started could not go on."""


class IntegrationError(RunError):
    """Newton's method did not converge within the allowed iterations."""


class RunDivergedError(RunError):
    """The hub rate left the allowed range: the loop has lost control and the run is stopped."""
