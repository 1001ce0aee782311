"""One module per `copolicy` subcommand group: argument parsing and orchestration only; the work
is done by the packages below."""
