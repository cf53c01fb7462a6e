#!/usr/bin/env bash
# Regenerate the study's generated tables and figures in docs/study/ from finished campaigns.
#
# Usage: bash docs/study/scripts/regenerate.sh [PART ...]
#   PART: study assumptions feeding fidelity design reports variants band (default: all of them)
#   OUT=dir  writes there instead of docs/study (e.g. OUT=/tmp/regen to diff against the committed tables)
#
# Reads each campaign's results folder (campaign.output in its TOML, results/<name>/ by default) read only;
# a campaign that has not finished makes its part fail with the command's one-line error (run it first,
# `mpirun -np 2 wallimpact run campaigns/<name>.toml`; docs/study/summary.md says what each costs).
# Hand-written notes (summary.md, *_notes.md, band.md, clump_damping's and the depth-averaged tier's
# findings) are not touched; the depth-averaged tier's tables have their own scripts
# (docs/study/depth_averaged_validation.py, docs/study/tier_ladder.py).
set -euo pipefail
cd "$(dirname "$0")/../../.."
OUT=${OUT:-docs/study}
C=campaigns
parts=("$@")
[ ${#parts[@]} -eq 0 ] && parts=(study assumptions feeding fidelity design reports variants band)

run() { echo "+ $*" >&2; "$@"; }

for part in "${parts[@]}"; do
  case $part in
    study)        # ladder.md, combined.md, slopes.md, claims, windows, figures 4-6, study.md
      run wallimpact study --ladder $C/ladder.toml --check $C/ladder_check.toml --slopes $C/slopes.toml -o "$OUT" ;;
    assumptions)  # the decomposition of the seed's gap, per variant and anchor
      run wallimpact study --slopes $C/slopes.toml --assumptions -o "$OUT" ;;
    feeding)      # window anchors, common time base, bore speed
      run wallimpact study --slopes $C/slopes.toml --feeding -o "$OUT" ;;
    fidelity)     # shape and contact-law rungs, the seed's claims at seed fidelity (after study: its figure wins)
      run wallimpact study --fidelity --shapes $C/shape_ladder.toml --seed-fidelity $C/seed_fidelity.toml \
        --reference $C/fidelity_reference.toml --slopes $C/slopes.toml --ladder $C/ladder.toml -o "$OUT" ;;
    design)       # the run-out sweep and the design coefficients
      run wallimpact study --design --runout $C/runout.toml --slopes $C/slopes.toml -o "$OUT" ;;
    reports)      # the slope report of each seed-fidelity campaign
      for name in seed_fidelity seed_fidelity_member fidelity_reference; do
        run wallimpact study --slopes $C/$name.toml -o "$OUT/$name"
      done ;;
    variants)     # one scene key changed against its reference campaign
      run wallimpact study --variant $C/gate_reset.toml --against $C/slopes.toml --knob release.gate -o "$OUT"
      tmp=$(mktemp -d)
      run wallimpact study --variant $C/seed_fidelity_member.toml --against $C/seed_fidelity.toml \
        --knob contacts.clump_damping -o "$tmp"
      run wallimpact study --variant $C/seed_fidelity_gate.toml --against $C/seed_fidelity.toml \
        --knob release.gate -o "$tmp"
      mv "$tmp/seed_fidelity_member.md" "$OUT/clump_damping.md"
      mv "$tmp/seed_fidelity_gate.md" "$OUT/gate_reset_seed_fidelity.md"
      rmdir "$tmp" ;;
    band)         # the model's own band and Sobol indices
      run wallimpact band $C/slopes.toml -o "$OUT/band"
      run wallimpact band $C/seed_fidelity.toml -o "$OUT/band_seed_fidelity" ;;
    *) echo "regenerate.sh: unknown part '$part' (allowed: study assumptions feeding fidelity design reports variants band)" >&2
       exit 2 ;;
  esac
done
