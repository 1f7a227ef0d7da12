"""Helpers shared by the tests of the application layer."""


def assert_clean_error(captured, *fragments):
    """The CLI's invalid-input message: one 'wavecouple: error:' line naming the key, no traceback."""
    err = captured.err
    assert err.startswith("wavecouple: error:"), err
    assert "Traceback" not in err and "Traceback" not in captured.out
    for f in fragments:
        assert f in err, f"{f!r} not in {err!r}"
