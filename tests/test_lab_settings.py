"""The course's lab does not ask "Would you like to get notified about official Jupyter news?".

``run.py`` writes the answer ("Never") into the environment's JupyterLab ``overrides.json``,
the defaults of every user of that environment, so a fresh user is not asked over lesson 1.
"""
import json
import pathlib

import run  # the README's two commands (conftest puts the course folder on sys.path)

SCHEMAS = pathlib.Path(run.venv_python()).parents[1] / "share" / "jupyter" / "lab" / "schemas"


def overrides(venv):
    return json.loads((venv / "share" / "jupyter" / "lab" / "settings" / "overrides.json").read_text())


def test_news_prompt_is_answered_never_in_the_environment(tmp_path):
    run.install_lab_settings(tmp_path)
    notification = overrides(tmp_path)["@jupyterlab/apputils-extension:notification"]
    assert notification["fetchNews"] == "false" and notification["checkForUpdates"] is False


def test_other_overrides_are_kept(tmp_path):
    path = tmp_path / "share" / "jupyter" / "lab" / "settings" / "overrides.json"
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps({"@jupyterlab/apputils-extension:themes": {"theme": "JupyterLab Dark"},
                                "@jupyterlab/apputils-extension:notification": {"doNotDisturbMode": True}}))
    run.install_lab_settings(tmp_path)
    settings = overrides(tmp_path)
    assert settings["@jupyterlab/apputils-extension:themes"] == {"theme": "JupyterLab Dark"}
    assert settings["@jupyterlab/apputils-extension:notification"] == {
        "doNotDisturbMode": True, "fetchNews": "false", "checkForUpdates": False}


def test_the_settings_exist_in_the_installed_jupyterlab():
    # a misspelt plugin or key would be ignored silently: check them against JupyterLab's schemas
    for plugin, values in run.LAB_SETTINGS.items():
        package, name = plugin.rsplit(":", 1)
        schema = json.loads((SCHEMAS / package / f"{name}.json").read_text())
        for key, value in values.items():
            spec = schema["properties"][key]
            allowed = [choice["const"] for choice in spec.get("oneOf", [])] or [True, False]
            assert value in allowed, (plugin, key, value)
