"""Names the published example programs import or read that the port of those programs found
missing (issue 11, acceptance check): the published module's ``logger`` and the published
``state.message``. No core needed: these are module-level names.
"""
from __future__ import annotations

import logging

import pytest

from arm_commander.api import general_commander
from arm_commander.api.published_names import LOGGER_NAME
from arm_commander.api.states import GeneralCommanderStates


def test_the_published_logger_is_importable_with_general_commander():
    from arm_commander.api.general_commander import GeneralCommander, logger  # the published import line, ported

    assert GeneralCommander is general_commander.GeneralCommander
    assert isinstance(logger, logging.Logger) and logger.name == LOGGER_NAME
    assert "logger" in general_commander.__all__


def test_the_published_logger_shows_info_once():
    from arm_commander.api.general_commander import logger
    from arm_commander.api.published_names import _app_logger

    assert _app_logger() is logger   # building it again adds no second handler
    ours = [h for h in logger.handlers if getattr(h, "_arm_commander_app", False)]
    assert len(ours) == 1 and isinstance(ours[0], logging.StreamHandler)
    assert logger.isEnabledFor(logging.INFO) and not logger.propagate   # shown once, not again by root
    record = logger.makeRecord(logger.name, logging.INFO, __file__, 1, "ported program says hello", (), None)
    assert "ported program says hello" in ours[0].format(record)


@pytest.mark.parametrize("state", list(GeneralCommanderStates))
def test_state_message_is_a_loud_difference_naming_ours(state):
    with pytest.raises(AttributeError) as info:
        _ = state.message
    text = str(info.value)
    assert f"GeneralCommanderStates.{state.name}.message" in text
    assert "get_latest_outcome().message" in text


def test_state_message_does_not_hide_the_states_other_attributes():
    assert GeneralCommanderStates.SUCCEEDED.is_final and not GeneralCommanderStates.BUSY.is_final
    assert not hasattr(GeneralCommanderStates.ABORTED, "message")   # hasattr sees the AttributeError
    assert [s.name for s in GeneralCommanderStates] == ["INIT", "READY", "BUSY", "SUCCEEDED", "ABORTED", "ERROR"]
