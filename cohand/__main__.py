from cohand.cli import entry

raise SystemExit(entry())
