# expect.sh - helpers shared by the command-line test scripts (sourced, not
# run). The sourcing script sets $tmp (a scratch directory) first; the
# helpers count into $passes and $failures, which the script reports with
# `summary` at the end (its exit status is that of summary).

failures=0
passes=0

fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect STATUS REGEX CMD...: exit status STATUS; for an error (1) stderr must
# be exactly one line matching REGEX, for a usage error (2) its first line
# must match (the usage text follows; empty REGEX: not checked).
expect() {
    local want=$1 regex=$2
    shift 2
    "$@" >"$tmp/out" 2>"$tmp/err"
    local got=$?
    if [[ $got != "$want" ]]; then
        fail "$* -> exit $got, expected $want; stderr: $(head -c 500 "$tmp/err")"
        return
    fi
    if [[ -n $regex ]]; then
        local lines
        lines=$(wc -l <"$tmp/err")
        if [[ $want == 1 && $lines != 1 ]]; then
            fail "$* -> $lines lines on stderr, expected 1: $(head -c 500 "$tmp/err")"
            return
        fi
        # usage errors: the message comes first (the usage text may follow)
        if [[ $want == 2 ]] && ! head -1 "$tmp/err" | grep -Eq -- "$regex"; then
            fail "$* -> the first stderr line does not match /$regex/: $(head -c 500 "$tmp/err")"
            return
        fi
        if ! grep -Eq -- "$regex" "$tmp/err"; then
            fail "$* -> stderr does not match /$regex/: $(head -c 500 "$tmp/err")"
            return
        fi
    fi
    passes=$((passes + 1))
}

# re_quote TEXT: TEXT with the characters special to grep -E escaped.
re_quote() { printf '%s' "$1" | sed 's#[][\.*^$+?(){}|]#\\&#g'; }

summary() {
    echo "$passes passed, $failures failed"
    [[ $failures == 0 ]]
}
