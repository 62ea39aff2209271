# Render regression tests on lavapipe (Mesa's CPU Vulkan driver), for GitHub Actions.
#
# Copy to .github/workflows/puppetry-ci.yml. It builds puppetry from this repository; a team
# using puppetry from elsewhere replaces the "Build puppetry" step with its own install
# (e.g. `cargo install --locked --git <puppetry repository> puppetry`) and SUITE below.
#
# - `test`: the suite split over three shards; each uploads its report and diff images,
#   also (especially) when it fails.
# - `update-goldens`: run by hand (Actions tab → Run workflow) to re-render goldens on
#   lavapipe; download the `goldens` artefact, look at it, commit what is right.
name: puppetry render regression

on:
  push:
  pull_request:
  workflow_dispatch:
    inputs:
      update:
        description: "Glob of cases whose goldens to rewrite (failing or missing only); '*' for all"
        required: false
        default: ""

env:
  SUITE: tests/render/suite.toml
  # Same vector width on every CPU, so renders match the goldens across machines.
  LP_NATIVE_VECTOR_WIDTH: "128"
  # Only lavapipe, even where the runner has a GPU.
  VK_ICD_FILENAMES: /usr/share/vulkan/icd.d/lvp_icd.x86_64.json
  CARGO_TERM_COLOR: always

jobs:
  test:
    if: github.event_name != 'workflow_dispatch' || github.event.inputs.update == ''
    runs-on: ubuntu-24.04
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3]
    steps:
      - uses: actions/checkout@v4
        with:
          lfs: true # if goldens or models are stored with Git LFS

      - name: Install lavapipe
        run: |
          sudo apt-get update
          sudo apt-get install -y mesa-vulkan-drivers vulkan-tools
          vulkaninfo --summary | grep -i llvmpipe

      - uses: dtolnay/rust-toolchain@stable
      - uses: Swatinem/rust-cache@v2

      - name: Build puppetry
        run: cargo build --release --locked --bin puppetry

      - name: Render and compare (shard ${{ matrix.shard }}/3)
        run: >
          target/release/puppetry test "$SUITE"
          --shard ${{ matrix.shard }}/3
          --out target/puppetry-test

      - name: Upload report and diff images
        if: ${{ !cancelled() }}
        uses: actions/upload-artifact@v4
        with:
          name: puppetry-test-shard-${{ matrix.shard }}
          path: target/puppetry-test/
          if-no-files-found: warn

      - name: Publish JUnit results
        if: ${{ !cancelled() }}
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: target/puppetry-test/junit.xml
          check_name: puppetry render regression (shard ${{ matrix.shard }})

  update-goldens:
    if: github.event_name == 'workflow_dispatch' && github.event.inputs.update != ''
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v4
        with:
          lfs: true
      - name: Install lavapipe
        run: |
          sudo apt-get update
          sudo apt-get install -y mesa-vulkan-drivers
      - uses: dtolnay/rust-toolchain@stable
      - uses: Swatinem/rust-cache@v2
      - name: Build puppetry
        run: cargo build --release --locked --bin puppetry
      - name: Re-render failing and missing goldens
        # The input goes through the environment, never into the script text.
        env:
          UPDATE_GLOB: ${{ github.event.inputs.update }}
        # Exit 1 here only means a shot outside the glob still fails; the goldens are written.
        run: >
          target/release/puppetry test "$SUITE"
          --update="$UPDATE_GLOB"
          --out target/puppetry-test || test $? -eq 1
      - name: Upload goldens
        uses: actions/upload-artifact@v4
        with:
          name: goldens
          path: |
            tests/render/golden/
            target/puppetry-test/report.html
