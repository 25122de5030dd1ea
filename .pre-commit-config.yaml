# pre-commit hooks: the same three checks .ci/run makes before the tests (docs/development.md).
#   pip install -e ".[test]" pre-commit && pre-commit install
# The hooks are local: they run the ruff and basedpyright of the test extra (ruff pinned in pyproject.toml),
# so a commit is checked by exactly the versions CI uses, and nothing is downloaded at commit time.
repos:
  - repo: local
    hooks:
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types_or: [python, pyi]
      - id: ruff
        name: ruff check
        entry: ruff check --fix
        language: system
        types_or: [python, pyi]
      - id: pyright
        name: pyright (basedpyright, basic)
        # The whole project, not the staged files: a change in one module can break a caller's types.
        entry: basedpyright
        language: system
        types: [python]
        pass_filenames: false
