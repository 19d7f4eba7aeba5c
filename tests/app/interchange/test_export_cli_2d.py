"""``inbetween export --lottie / --spine``: files, warnings, --strict, standard output."""

import json

from app.cli import main


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_lottie_and_spine_files_are_written_with_a_summary(tmp_path, capsys):
    lottie, spine = tmp_path / "ball.json", tmp_path / "ball.spine.json"
    status, out, err = run(capsys, "export", "assets/ball.json", "--lottie", str(lottie),
                           "--spine", str(spine))
    assert status == 0 and err == ""
    animation = json.loads(lottie.read_text())
    skeleton = json.loads(spine.read_text())
    assert animation["fr"] == 24 and len(animation["layers"]) >= 9
    assert skeleton["skeleton"]["spine"].startswith("4.2") and "animation" in skeleton["animations"]
    assert f"wrote {lottie}: {len(animation['layers'])} layers" in out
    assert f"wrote {spine}: {len(skeleton['bones'])} bones" in out


def test_what_lottie_cannot_hold_is_a_warning_line_or_with_strict_an_error(tmp_path, capsys):
    out_file = tmp_path / "lamp.json"
    status, out, err = run(capsys, "export", "assets/lamp.json", "--lottie", str(out_file))
    warnings = err.strip().splitlines()
    assert status == 0 and warnings and out_file.exists()
    assert all(line.startswith("inbetween: warning: assets/lamp.json: ") for line in warnings)
    assert f"{len(warnings)} warnings" in out
    strict = tmp_path / "strict.json"
    status, out, err = run(capsys, "export", "assets/lamp.json", "--lottie", str(strict),
                           "--strict")
    assert status == 2 and len(err.strip().splitlines()) == 1 and not strict.exists()
    assert err.startswith("inbetween: error: assets/lamp.json: ")


def test_spine_to_standard_output_is_strict_json_and_the_summary_goes_to_stderr(capsysbinary):
    status = main(["export", "assets/pendulum.json", "--spine", "-"])
    out, err = capsysbinary.readouterr()
    assert status == 0 and b"wrote standard output" in err
    assert json.loads(out, parse_constant=lambda name: 1 / 0)["skeleton"]["fps"] == 24


def test_two_outputs_on_standard_output_are_refused(capsys):
    status, out, err = run(capsys, "export", "assets/ball.json", "--lottie", "-", "--spine", "-")
    assert status == 2 and out == "" and "only one output" in err
