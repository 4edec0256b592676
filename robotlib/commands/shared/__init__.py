"""What several commands share: option types and blocks (`options`), and the console's
progress bars, summary and live stream (`console`). Not a command: `robotlib.cli` skips it."""
