"""Figures and tables in docs/ that are derived from data are held to it."""

from mlcms import ROOT


def test_firmware_doc_pin_maps_are_the_constraint_files():
    from firmware.boards import pin_tables_markdown

    doc = (ROOT / "docs" / "firmware.md").read_text()
    assert pin_tables_markdown() in doc, "docs/firmware.md's pin maps differ from constraints/*.toml"
