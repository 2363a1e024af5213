#!/usr/bin/env bash
# fuzz.sh [SECONDS] - fuzz the .osim and TSV readers with libFuzzer for a
# bounded time (default 60 s per target; not part of ctest).
#
# Configures build-fuzz/ with clang, -DMSK_FUZZ=ON and -DMSK_SANITIZE=ON
# (ASan + UBSan, UBSan findings abort so libFuzzer counts them), builds
# fuzz_osim and fuzz_tsv, seeds build-fuzz/corpus/<target> with the shared
# models, a few hand-made .osim snippets and some reference TSVs, then runs
# each target for SECONDS. Logs: build-fuzz/<target>.log; crashing,
# leaking or slow inputs: build-fuzz/artifacts/<target>-*. Exits non-zero
# when libFuzzer reports anything for either target.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-60}
if [[ ! $seconds =~ ^[1-9][0-9]*$ ]]; then
    echo "usage: scripts/fuzz.sh [SECONDS]  (a positive integer, per target)" >&2
    exit 2
fi
shared=${MSK_SHARED:-../shared}
for f in "$shared/models/Hamner_modified.osim" "$shared/reference/opensim43"; do
    [[ -e $f ]] || { echo "fuzz.sh: $f not found (set MSK_SHARED)" >&2; exit 1; }
done
command -v clang >/dev/null || { echo "fuzz.sh: clang not found" >&2; exit 1; }

build=build-fuzz
cmake -S . -B "$build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DMSK_FUZZ=ON -DMSK_SANITIZE=ON -DMSK_SHARED="$shared" >"$build.configure.log" 2>&1 ||
    { cat "$build.configure.log" >&2; exit 1; }
mv "$build.configure.log" "$build/configure.log"
cmake --build "$build" -j2 --target fuzz_osim fuzz_tsv

# ---- seed corpora --------------------------------------------------------------
osim=$build/corpus/fuzz_osim
tsv=$build/corpus/fuzz_tsv
mkdir -p "$osim" "$tsv" "$build/artifacts"
cp "$shared/models/Hamner_modified.osim" "$osim/seed_hamner.osim"
for case in 12 14; do
    cp "$shared/reference/opensim43-scaled/case${case}_scaled.osim" "$osim/seed_case${case}.osim"
    cp "$shared/reference/opensim43-scaled/case${case}_scale_factors.tsv" "$tsv/seed_case${case}_scales.tsv"
done

# Every component type the reader knows, in 90 lines: the mutations that
# matter reach the reader's branches sooner than in the 10000-line model.
cat >"$osim/seed_small.osim" <<'EOF'
<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
<Model name="small">
<length_units>meters</length_units>
<force_units>N</force_units>
<gravity>0 -9.81 0</gravity>
<Ground name="ground"><WrapObjectSet><objects /></WrapObjectSet></Ground>
<BodySet><objects>
<Body name="thigh"><mass>8</mass><mass_center>0 -0.2 0</mass_center><inertia>0.1 0.02 0.1 0 0 0</inertia>
<attached_geometry><Mesh name="m"><scale_factors>1 1 1</scale_factors></Mesh></attached_geometry></Body>
<Body name="shank"><mass>3.5</mass><mass_center>0 -0.2 0</mass_center><inertia>0.05 0.005 0.05 0 0 0</inertia></Body>
<Body name="foot"><mass>1</mass><mass_center>0.1 0 0</mass_center><inertia>0.001 0.004 0.004 0 0 0</inertia></Body>
</objects></BodySet>
<JointSet><objects>
<CustomJoint name="hip">
<socket_parent_frame>ground_offset</socket_parent_frame>
<socket_child_frame>thigh_offset</socket_child_frame>
<frames>
<PhysicalOffsetFrame name="ground_offset"><socket_parent>/ground</socket_parent><translation>0 1 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>
<PhysicalOffsetFrame name="thigh_offset"><socket_parent>/bodyset/thigh</socket_parent><translation>0 0 0</translation><orientation>0 0.1 0</orientation></PhysicalOffsetFrame>
</frames>
<coordinates>
<Coordinate name="hip_flexion"><default_value>0.1</default_value><range>-1 2</range><clamped>true</clamped><locked>false</locked></Coordinate>
<Coordinate name="hip_adduction"><default_value>0</default_value><range>-0.5 0.5</range></Coordinate>
</coordinates>
<SpatialTransform>
<TransformAxis name="rotation1"><coordinates>hip_flexion</coordinates><axis>0 0 1</axis><LinearFunction name="function"><coefficients>1 0</coefficients></LinearFunction></TransformAxis>
<TransformAxis name="rotation2"><coordinates>hip_adduction</coordinates><axis>1 0 0</axis><MultiplierFunction name="function"><function><PolynomialFunction><coefficients>0 1 0.1</coefficients></PolynomialFunction></function><scale>1.1</scale></MultiplierFunction></TransformAxis>
<TransformAxis name="rotation3"><coordinates></coordinates><axis>0 1 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
<TransformAxis name="translation1"><coordinates>hip_flexion</coordinates><axis>1 0 0</axis><SimmSpline name="function"><x>-1 0 1 2</x><y>0 0.01 0.015 0.01</y></SimmSpline></TransformAxis>
<TransformAxis name="translation2"><axis>0 1 0</axis></TransformAxis>
<TransformAxis name="translation3"><coordinates></coordinates><axis>0 0 1</axis></TransformAxis>
</SpatialTransform>
</CustomJoint>
<PinJoint name="knee">
<socket_parent_frame>/bodyset/thigh</socket_parent_frame>
<socket_child_frame>/bodyset/shank</socket_child_frame>
<coordinates><Coordinate name="knee_angle"><default_value>0</default_value><range>-2 0.1</range></Coordinate></coordinates>
</PinJoint>
<WeldJoint name="ankle">
<socket_parent_frame>shank_offset</socket_parent_frame>
<socket_child_frame>foot</socket_child_frame>
<frames><PhysicalOffsetFrame name="shank_offset"><socket_parent>/bodyset/shank</socket_parent><translation>0 -0.4 0</translation></PhysicalOffsetFrame></frames>
</WeldJoint>
</objects></JointSet>
<ConstraintSet><objects /></ConstraintSet>
<ContactGeometrySet><objects>
<ContactHalfSpace name="floor"><socket_frame>/ground</socket_frame><location>0 0 0</location><orientation>0 0 -1.5707963</orientation></ContactHalfSpace>
<ContactSphere name="heel"><socket_frame>/bodyset/foot</socket_frame><location>0 -0.01 0</location><radius>0.03</radius></ContactSphere>
</objects></ContactGeometrySet>
<MarkerSet><objects>
<Marker name="knee_lat"><socket_parent_frame>/bodyset/shank</socket_parent_frame><location>0 0 0.05</location></Marker>
</objects></MarkerSet>
<ForceSet><objects>
<Thelen2003Muscle name="vas">
<GeometryPath><PathPointSet><objects>
<PathPoint name="vas-P1"><socket_parent_frame>/bodyset/thigh</socket_parent_frame><location>0.03 -0.2 0.02</location></PathPoint>
<ConditionalPathPoint name="vas-P2"><socket_parent_frame>/bodyset/thigh</socket_parent_frame><location>0.04 -0.38 0</location><socket_coordinate>/jointset/knee/knee_angle</socket_coordinate><range>-2 -1.4</range></ConditionalPathPoint>
<MovingPathPoint name="vas-P3"><socket_parent_frame>/bodyset/shank</socket_parent_frame>
<socket_x_coordinate>/jointset/knee/knee_angle</socket_x_coordinate><socket_y_coordinate>/jointset/knee/knee_angle</socket_y_coordinate><socket_z_coordinate>/jointset/knee/knee_angle</socket_z_coordinate>
<x_location><SimmSpline><x>-2 -1 0 0.1</x><y>0.01 0.03 0.05 0.05</y></SimmSpline></x_location>
<y_location><MultiplierFunction><function><LinearFunction><coefficients>0.01 0.02</coefficients></LinearFunction></function><scale>1.2</scale></MultiplierFunction></y_location>
<z_location><Constant><value>0.001</value></Constant></z_location>
</MovingPathPoint>
</objects></PathPointSet><PathWrapSet><objects /></PathWrapSet></GeometryPath>
<max_isometric_force>1000</max_isometric_force><optimal_fiber_length>0.09</optimal_fiber_length><tendon_slack_length>0.12</tendon_slack_length><pennation_angle_at_optimal>0.05</pennation_angle_at_optimal><max_contraction_velocity>10</max_contraction_velocity>
</Thelen2003Muscle>
<Millard2012EquilibriumMuscle name="ham">
<GeometryPath><PathPointSet><objects>
<PathPoint><socket_parent_frame>/ground</socket_parent_frame><location>-0.05 1 0</location></PathPoint>
<PathPoint><socket_parent_frame>/bodyset/shank</socket_parent_frame><location>-0.02 -0.05 0</location></PathPoint>
</objects></PathPointSet></GeometryPath>
<max_isometric_force>800</max_isometric_force><optimal_fiber_length>0.1</optimal_fiber_length><tendon_slack_length>0.3</tendon_slack_length><pennation_angle_at_optimal>0</pennation_angle_at_optimal>
</Millard2012EquilibriumMuscle>
<SmoothSphereHalfSpaceForce name="heel_floor"><socket_sphere>/contactgeometryset/heel</socket_sphere><socket_half_space>/contactgeometryset/floor</socket_half_space>
<stiffness>1000000</stiffness><dissipation>2</dissipation><static_friction>0.8</static_friction><dynamic_friction>0.8</dynamic_friction><viscous_friction>0.5</viscous_friction><transition_velocity>0.2</transition_velocity></SmoothSphereHalfSpaceForce>
<CoordinateActuator name="ca"><coordinate>hip_flexion</coordinate></CoordinateActuator>
</objects></ForceSet>
</Model>
</OpenSimDocument>
EOF
printf '<?xml version="1.0"?>\n<OpenSimDocument Version="40000"><Model name="m"><BodySet><objects /></BodySet></Model></OpenSimDocument>\n' \
    >"$osim/seed_empty_model.osim"
printf '<OpenSimDocument Version="40000"><Model><BodySet><objects><Body name="b"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia><WrapObjectSet><objects><WrapCylinder name="w"/></objects></WrapObjectSet></Body></objects></BodySet></Model></OpenSimDocument>\n' \
    >"$osim/seed_wrap.osim"
# Internal DTD subset with entities: the reader must neither expand them
# without bound nor load external ones.
printf '<?xml version="1.0"?>\n<!DOCTYPE OpenSimDocument [<!ENTITY m "2.5"><!ENTITY e SYSTEM "/etc/passwd">]>\n<OpenSimDocument Version="40000"><Model><BodySet><objects><Body name="b"><mass>&m;</mass><mass_center>0 0 &e;</mass_center><inertia>1 1 1 0 0 0</inertia></Body></objects></BodySet></Model></OpenSimDocument>\n' \
    >"$osim/seed_entities.osim"

# A few OpenSim 4.3 reference tables (inputs and expected outputs), whole and
# cut to their first rows, and small hand-made edge cases.
for f in vas_med_l.inputs.tsv vas_med_l.expected.tsv add_mag2_l.inputs.tsv; do
    src=$shared/reference/opensim43/$f
    [[ -r $src ]] || continue
    cp "$src" "$tsv/seed_$f"
    head -n 4 "$src" >"$tsv/seed_head_$f"
done
printf 'knee_angle_l\tscale.femur_l.x\n-1\t1.1\n0\t1\n' >"$tsv/seed_eval.tsv"
printf 'a\tb\r\n1e-3\t-2.5E+2\r\n\r\n+0\t-0\r\n' >"$tsv/seed_crlf.tsv"
printf 'a\tb\tc\n1\t\t3\n4\t5\n' >"$tsv/seed_ragged.tsv"
printf 'x\nnan\ninf\n0x10\n1e999\n4.9e-324\n' >"$tsv/seed_numbers.tsv"

# ---- run -------------------------------------------------------------------------
# Each target first runs every seed once at full length (the 600 kB models
# included), then fuzzes with inputs of at most MAX_LEN bytes: mutating the
# whole model runs ~150 inputs/s, 64 kB inputs ~8000/s. The corpus keeps what
# earlier runs found.
max_len=${MAX_LEN:-65536}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
for target in fuzz_osim fuzz_tsv; do
    corpus=$build/corpus/$target
    log=$build/$target.log
    dict=()
    [[ $target == fuzz_osim ]] && dict=(-dict=tests/fuzz/osim.dict)
    echo "== $target: seeds, then ${seconds} s of fuzzing (inputs <= $max_len bytes); log $log"
    rc=0
    "$build/tests/$target" -timeout=10 -rss_limit_mb=2048 \
        -artifact_prefix="$build/artifacts/$target-" "$corpus"/seed_* >"$log" 2>&1 || rc=$?
    if [[ $rc == 0 ]]; then
        echo "   $(ls "$corpus"/seed_* | wc -l) seeds run at full length: ok"
        "$build/tests/$target" "${dict[@]}" -max_total_time="$seconds" -max_len="$max_len" \
            -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
            -artifact_prefix="$build/artifacts/$target-" "$corpus" >>"$log" 2>&1 || rc=$?
        # The last status line (executions, coverage, corpus) and the final stats.
        grep -E '^#[0-9]+' "$log" | tail -n 1 || true
        grep -E '^stat::' "$log" || true
    fi
    if [[ $rc != 0 ]]; then
        echo "!! $target: libFuzzer exited with status $rc; findings:"
        grep -E 'ERROR: |SUMMARY: |runtime error|Test unit written to|artifact_prefix' "$log" |
            head -n 20 || true
        status=1
    else
        echo "ok $target: no crash, leak or timeout"
    fi
done
exit $status
