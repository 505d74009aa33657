"""Placeholder for 'pickseg segment' until its module lands (replace this whole file)."""

from ..errors import PicksegError


def add_parser(sub, name, help_text):
    return sub.add_parser(name, help=help_text, description=help_text)


def run(args):
    raise PicksegError(None, "'segment' is not built yet")
