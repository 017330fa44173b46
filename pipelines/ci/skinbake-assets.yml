# Example CI workflow (GitHub Actions syntax; GitLab/Jenkins map one-to-one):
# install skinbake, bake the characters, validate them, publish JUnit results.
# tests/pipelines/test_ci_example.py runs the same `run:` commands.
name: skin-assets
on: [push, pull_request]
jobs:
  bake-and-validate:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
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
