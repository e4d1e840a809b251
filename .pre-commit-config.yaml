# The habits of `make lint`, before each commit (`pre-commit install`, with pre-commit from your
# package manager). The hooks run the project environment's own tools (`make setup` makes it),
# so nothing is fetched and the versions are those the tests use.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff (F, B, I, UP)
        entry: .venv/bin/ruff check --fix
        language: system
        types: [python]
      - id: mypy
        name: mypy --strict (package, tests, bench, docs)
        entry: .venv/bin/mypy --no-error-summary
        language: system
        types: [python]
        pass_filenames: false
      - id: import-contracts
        name: import contracts (docs/architecture.md's layers)
        entry: .venv/bin/lint-imports --no-cache --no-logo
        language: system
        types: [python]
        pass_filenames: false
