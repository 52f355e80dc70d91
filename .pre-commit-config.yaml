# The same checks as CI (scripts/test.sh), with the same pinned tools: the project's .venv.
#   ./scripts/setup.sh && .venv/bin/pre-commit install
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff (pinned in requirements.txt)
        entry: .venv/bin/ruff check
        language: system
        types: [python]
      - id: mypy
        name: mypy on the pure libraries ([tool.mypy] in pyproject.toml)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        types: [python]
