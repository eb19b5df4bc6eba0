"""A resume that would build a different learner than the checkpoint holds is one clear error."""

import pytest

from pipeline.learn.checkpoint import CheckpointError, check_resume_config


def test_a_changed_critic_form_names_the_flag_to_resume_with():
    state = {"config": {"critic": "twin_v", "num_critics": 2, "use_context": True}}
    with pytest.raises(CheckpointError, match=r"trained with critic 'twin_v'.*resume with --critic twin_v$"):
        check_resume_config(state, {"critic": "twin", "num_critics": 2, "use_context": True}, "last.pt")


def test_a_bool_field_names_its_flag_form():
    state = {"config": {"use_context": False}}
    with pytest.raises(CheckpointError, match="resume with --no-use-context$"):
        check_resume_config(state, {"use_context": True}, "last.pt")


def test_the_same_learner_or_an_old_checkpoint_passes():
    config = {"critic": "twin", "num_critics": 2, "seed": 3, "total_frames": 100}
    check_resume_config({"config": dict(config, total_frames=900, seed=4)}, config, "last.pt")  # not shaping
    check_resume_config({}, config, "last.pt")  # written before checkpoints kept their config
    check_resume_config({"config": {"critic": "twin_v"}}, {"seed": 0}, "last.pt")  # a field the run lacks
