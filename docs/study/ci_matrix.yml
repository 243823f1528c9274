# A carina study split over a CI matrix (GitHub Actions), then merged.
# Copy to .github/workflows/study.yml; run it from the Actions tab ("Run workflow").
# Each matrix job runs one shard (`carina study --shard K/SHARDS`: the models whose index
# % SHARDS == K-1) and uploads its folder; the merge job downloads every shard and writes
# the whole study (study.csv, study_summary.md, the plots, runs/) as one artifact.
name: carina-study

on:
  workflow_dispatch:
    inputs:
      models:
        description: "random tissue models in the study"
        default: "100"
      seed:
        description: "the study's seed"
        default: "1"

env:
  SHARDS: 4 # keep equal to the length of matrix.shard below
  MODELS: ${{ inputs.models || '100' }}
  SEED: ${{ inputs.seed || '1' }}
  CARGO_TERM_COLOR: never

jobs:
  shard:
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3, 4]
    steps:
      - uses: actions/checkout@v4
      - uses: actions/cache@v4
        with:
          path: |
            ~/.cargo/registry
            target
          key: carina-release-${{ hashFiles('Cargo.lock') }}
      - name: Build
        run: cargo build --release -p carina
      - name: ONNX Runtime for the perception model
        run: make venv
      - name: Shard ${{ matrix.shard }} of ${{ env.SHARDS }}
        run: >
          target/release/carina study --models "$MODELS" --seed "$SEED"
          --shard "${{ matrix.shard }}/$SHARDS" --jobs "$(nproc)"
          --out "shards/shard_${{ matrix.shard }}"
      - uses: actions/upload-artifact@v4
        with:
          name: study-shard-${{ matrix.shard }}
          path: shards/shard_${{ matrix.shard }}

  merge:
    needs: shard
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/cache@v4
        with:
          path: |
            ~/.cargo/registry
            target
          key: carina-release-${{ hashFiles('Cargo.lock') }}
      - name: Build
        run: cargo build --release -p carina
      - uses: actions/download-artifact@v4
        with:
          pattern: study-shard-*
          path: shards
      - name: Merge
        # download-artifact puts each artifact in shards/<artifact name>.
        run: target/release/carina study merge shards/study-shard-* --out study
      - name: Summary
        run: cat study/study_summary.md >> "$GITHUB_STEP_SUMMARY"
      - uses: actions/upload-artifact@v4
        with:
          name: study
          path: study
