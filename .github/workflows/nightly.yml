# Nightly design regressions (docs/regression.md) and the paper's validation bands
# (docs/validation.md), on a schedule and by hand. The reports, the JUnit files and the plots are
# uploaded whatever the outcome; the job fails when a design drifts from its baseline or a band
# is missed that docs/validation.md does not document.
name: nightly

on:
  schedule:
    - cron: "17 2 * * *"
  workflow_dispatch:

permissions:
  contents: read

jobs:
  regressions:
    runs-on: ubuntu-latest
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v5
      - uses: dtolnay/rust-toolchain@stable
      - name: Build
        run: cargo build --release --locked
      - name: Nightly design regression
        id: regress
        continue-on-error: true
        run: |
          mkdir -p reports
          cargo run --release --locked -- regress configs/regression/nightly.toml \
            --junit reports/nightly.xml --markdown reports/nightly.md --plots reports/nightly-plots
      - name: The paper's validation bands
        id: validate
        continue-on-error: true
        run: |
          mkdir -p reports/figures
          cargo run --release --locked -- validate --out-dir reports/figures \
            --junit reports/validation.xml --markdown reports/validation.md
      - name: Upload the reports
        if: always()
        uses: actions/upload-artifact@v6
        with:
          name: nightly-reports
          path: reports/
      - name: Fail on drift or an undocumented miss
        if: steps.regress.outcome == 'failure' || steps.validate.outcome == 'failure'
        run: |
          echo "regression: ${{ steps.regress.outcome }}, validation: ${{ steps.validate.outcome }}"
          exit 1
