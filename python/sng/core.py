"""The SNG core from Python: the C++ library ``sng_core`` bound as ``sng._sng_core``.

One implementation for the car and the data pipeline: the runtime links the C++ library, dataset
and training code call the same functions here. Names and argument names are those of the C++
API (``cpp/sng/*.h``; definitions in ``cpp/sng/README.md``):

- ``Route(points, maneuvers)``: ``points`` a (P, 2) world-frame array; ``maneuvers`` a list of
  ``Maneuver`` or a (K, 4) array ``[s, action, hint, exit_number]`` (``sample.MAN_*`` columns).
  Properties ``points``, ``cumulative_s``, ``maneuvers``, ``maneuvers_array``, ``length``;
  methods ``PointAt(s)``, ``PointsAt(s)``, ``TangentAt(s)``, ``YawAt(s)``, ``SegmentAt(s)``.
- ``Localize(route, ego, s_hint=None, params=SngParams())`` -> ``Localization``;
  ``LocalizeExhaustive(route, ego, params)`` (every segment: the reference of the grid search)
- ``ComputeNavigationPath(route, ego, s, num_points=4, spacing_m=10.0)`` -> ``NavigationPath``
- ``ComputeNoisyNavigationPath(route, ego, s, num_points, spacing_m, noise, noise_seed)``
- ``ComputeTbt(route, s, speed_mps, params=SngParams())`` -> ``Tbt``; ``TbtText(tbt)`` -> str;
  ``TbtTokens(text)`` and ``TbtVocabulary()`` for tokenisers; ``RoundTbtNumber(x)``;
  ``IsRoundaboutExit(maneuver)`` (a hint-only exit maneuver, action none + take-exit hint).
- ``DrivingCommand(route, ego, s)`` -> ``Command`` (``route=None`` gives ``Command.kUnknown``)
- ``ComputeSng(route, ego, speed_mps, s_hint=None, params=SngParams(), noise_seed=0)`` -> ``Sng``
- ``ComputeSngBatch(route, poses, speeds, params=SngParams(), s_hints=None, noise_seed=0)`` ->
  dict of numpy arrays: path (N, P, 2) float64, mask (N, P) uint8, s, lateral_offset,
  heading_error, distance_m, time_s (N,) float64, off_route (N,) bool, current_action,
  next_action, hint, next_hint, command (N,) int8, exit_number, next_exit_number (N,) int32,
  and text (list of N str).
  Row i equals ``ComputeSng(..., noise_seed=noise_seed + i)``.

``ego`` is a ``Pose2`` or a (3,) array ``[x, y, yaw]``. Enums (``Action``, ``Hint``,
``Command``) carry the LCM integer values (``int(Action.kTurnLeft) == 3``). Bad input raises
``ValueError`` naming the field and the value.
"""

from __future__ import annotations

try:
    from sng._sng_core import (
        Action,
        ActionName,
        ActionPhrase,
        Command,
        CommandName,
        ComputeNavigationPath,
        ComputeNoisyNavigationPath,
        ComputeSng,
        ComputeSngBatch,
        ComputeTbt,
        DrivingCommand,
        Hint,
        HintName,
        HintPhrase,
        IsRoundaboutExit,
        Localization,
        Localize,
        LocalizeExhaustive,
        Maneuver,
        NavigationPath,
        Ordinal,
        PathNoise,
        Pose2,
        RoundTbtNumber,
        Route,
        Sng,
        SngParams,
        Tbt,
        TbtText,
        TbtTokens,
        TbtVocabulary,
        WrapAngle,
        kCommandEndToleranceM,
        kCommandLateralM,
        kCommandLookaheadM,
        kMaxPathPoints,
        kMaxRoundaboutExit,
        kTbtNowS,
    )
except ImportError as error:  # pragma: no cover - only without a build
    raise ImportError(
        "sng._sng_core is not built: run 'SNG_JOBS=1 bash scripts/setup.sh' (or 'make build') "
        f"first ({error})"
    ) from error

__all__ = [
    "Action", "ActionName", "ActionPhrase", "Command", "CommandName", "ComputeNavigationPath",
    "ComputeNoisyNavigationPath", "ComputeSng", "ComputeSngBatch", "ComputeTbt", "DrivingCommand",
    "Hint", "HintName", "HintPhrase", "IsRoundaboutExit", "Localization", "Localize",
    "LocalizeExhaustive", "Maneuver", "NavigationPath", "Ordinal", "PathNoise", "Pose2",
    "RoundTbtNumber", "Route", "Sng", "SngParams", "Tbt", "TbtText", "TbtTokens", "TbtVocabulary",
    "WrapAngle", "kCommandEndToleranceM", "kCommandLateralM",
    "kCommandLookaheadM", "kMaxPathPoints", "kMaxRoundaboutExit", "kTbtNowS",
]
