"""Writing a figure prints nothing of matplotlib's internals: its note that a
legend at loc="best" is slow (a machine-load effect that names a source file)
is not shown to users, and it would make the docs transcripts flaky."""
import warnings

from derive.analysis.report import figure_files


class _Fig:
    def savefig(self, path, **kw):
        warnings.warn('Creating legend with loc="best" can be slow with large amounts of data.',
                      UserWarning)
        open(path, "wb").close()


def test_slow_legend_note_is_not_shown(tmp_path, monkeypatch):
    monkeypatch.setattr(figure_files, "plt", lambda: type("P", (), {"close": staticmethod(lambda f: None)}))
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        figure_files.save(_Fig(), tmp_path / "x.png")
    assert (tmp_path / "x.png").exists()
    assert not [w for w in seen if "Creating legend" in str(w.message)]
