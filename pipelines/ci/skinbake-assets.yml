# Example CI workflow (GitHub Actions syntax; GitLab/Jenkins map one-to-one):
# install skinbake, bake the characters, validate them, publish JUnit results.
# tests/pipelines/test_ci_example.py runs the same `run:` commands.
name: skin-assets
on: [push, pull_request]
jobs:
  bake-and-validate:
    runs-on: ubuntu-latest
    env:
      # numba's compiled kernels: a fresh machine compiles them once (2-3 min on 2 cores), so the
      # cache step below keeps them between runs. numba checks every entry against its source (a
      # content hash from numba 0.68; mtime and size before) and the CPU: a stale entry is
      # recompiled, never used. Measured: the sample's first bake 151 s, with the cache restored
      # into a fresh checkout at the same path 13 s (Dec 25 2026).
      NUMBA_CACHE_DIR: ${{ github.workspace }}/.numba-cache
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Keep numba's compiled kernels between runs
        uses: actions/cache@v4
        with:
          path: .numba-cache
          key: numba-${{ runner.os }}-py3.11-${{ hashFiles('pyproject.toml', 'skinbake/**/*.py') }}
          restore-keys: numba-${{ runner.os }}-py3.11-
      - name: Install skinbake
        id: install
        run: pip install -e .
      - name: Bake the characters
        run: skinbake batch sample_assets -o build --summary build/batch.json
      - name: Validate inputs and bakes (JUnit for the CI test view)
        run: |
          mkdir -p reports
          for c in sample_assets/*/; do
            n=$(basename "$c")
            skinbake validate "$c" --output "build/$n" --format junit -o "reports/$n.xml"
          done
      - name: Publish results
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: skinbake-reports
          path: reports/
