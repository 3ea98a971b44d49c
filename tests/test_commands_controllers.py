"""``indindo controllers``: every registered law, its label and what it reads."""

from indindo.analysis import cli


# ---------------------------------------------------------------- controllers
def test_controllers_lists_every_registered_key_in_order(capsys):
    from indindo.diagrams import registry

    code = cli.main(["controllers"])
    lines = capsys.readouterr().out.splitlines()
    assert (code, [line.split()[0] for line in lines]) == (0, list(registry.keys()))


def test_controllers_says_label_and_what_each_law_reads(capsys):
    from indindo.diagrams import registry

    cli.main(["controllers"])
    lines = capsys.readouterr().out.splitlines()
    assert all(line.split()[1] == e.label and line.endswith("reads: " + ", ".join(e.reads))
               for line, e in zip(lines, registry.entries()))
