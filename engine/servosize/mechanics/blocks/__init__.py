"""Transmission blocks (sec. 2.3, 2.5, 2.6): one module per family, ``build_block`` picks one."""

from __future__ import annotations

from servosize.mechanics.blocks.base import Block, BlockEval
from servosize.mechanics.blocks.geneva import Geneva
from servosize.mechanics.blocks.linkages import CrankSlider, FourBar, SlottedLever
from servosize.mechanics.blocks.simple import build_simple
from servosize.mechanics.blocks.tabulated import build_tabulated
from servosize.spec import BlockSpec

__all__ = ["Block", "BlockEval", "build_block"]

_SIMPLE = ("inertia", "gear", "belt", "pulley", "screw", "rack_pinion")


def build_block(spec: BlockSpec, output_kind: str | None = None) -> Block:
    """The block model of one ``BlockSpec`` (parameters already SI).

    Parameters
    ----------
    spec : BlockSpec
        The block.
    output_kind : str or None
        For ``table`` and ``multibody`` blocks only: ``"angle"`` or ``"length"`` output
        (the tables carry no unit kind); None: same as the input.

    Raises
    ------
    ModelError
        For a missing parameter or an impossible geometry, naming the block.
    """
    if spec.type in _SIMPLE:
        return build_simple(spec)
    if spec.type == "four_bar":
        return FourBar(spec)
    if spec.type == "crank_slider":
        return CrankSlider(spec)
    if spec.type == "slotted_lever":
        return SlottedLever(spec)
    if spec.type == "geneva":
        return Geneva(spec)
    if spec.type in ("table", "multibody"):
        return build_tabulated(spec, output_kind)
    raise Block(spec).error(f"unknown block type {spec.type!r}")
