"""``make target``: the generated C on the processors it flies on (beyond
the paper). :mod:`derive.target.cases` holds the input cases of every
emitted function, :mod:`derive.target.run` cross-compiles, runs under QEMU,
compares with the host and writes ``docs/target.md``."""
