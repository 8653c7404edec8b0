#!/bin/sh
# Writes scenarios/cfd-example/campaign.csv: the built-in model of the
# paper's reference aerostat written the way a CFD campaign reports it, for
# skysail's import example and tests. Run from the repository root after
# `cargo build --release`.
#
# - body axes (Fx along the hull towards the nose, Fy to its left), as
#   coefficients on the hull's volume^(2/3) (4/3 pi 6 m 1.5 m 1.5 m = 56.5
#   m^3, so S = 14.72 m^2) and its length (L = 12 m), moments about the nose;
# - the paper's ranges (hull angle -30..30 deg, sail angle -15..15 deg,
#   2.5..10 m/s) at breakpoints denser near zero;
# - four combinations never run, in mirrored pairs (so the declared symmetry
#   still holds): two inside the campaign, interpolated on import, and two at
#   its corners, outside it, filled from the model under out_of_range = "fill".
set -eu
out=scenarios/cfd-example/campaign.csv
./target/release/skysail table export scenarios/crop-survey.toml --out "$out.tmp" \
    --force-axes body --values coefficients \
    --reference-area-m2 14.72 --reference-length-m 12 \
    --moment-reference-from-nose-m 0 \
    --beta-deg=-30,-20,-10,-5,-2.5,0,2.5,5,10,20,30 \
    --gamma-deg=-15,-10,-5,-2.5,0,2.5,5,10,15 \
    --speed-mps 2.5,5,7.5,10
{
    echo "# A CFD campaign of the reference aerostat (synthetic: the built-in model, see"
    echo "# scripts/make-cfd-example.sh), body-axis coefficients about the nose."
    grep -v -e '^20,10,7.5,' -e '^-20,-10,7.5,' -e '^30,15,10,' -e '^-30,-15,10,' "$out.tmp"
} > "$out"
rm "$out.tmp"
echo "wrote $out"
