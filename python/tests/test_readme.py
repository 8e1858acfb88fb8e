"""The ten-line example of python/README.md runs (from the repository's root, as it is written)."""

import re

from conftest import REPO


def test_readme_example_runs(monkeypatch, capsys):
    text = (REPO / "python" / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "python/README.md has no python block"
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 12
    monkeypatch.chdir(REPO)
    exec(compile(code, "python/README.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert len(out) >= 3  # numpy may wrap the eigenvalues over lines
    # the end time of Fig. 2 in orbits and the end length (m) within the stop tolerance of 30 km
    t_orbits, l_end = map(float, out[0].split())
    assert 1.0 < t_orbits < 10.0 and abs(l_end - 30e3) <= 60.0
    assert out[-1].startswith('MonteCarloResult("chain_law24_fig5a": 10 runs')
