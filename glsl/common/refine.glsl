// Refinements of a bracket [above, below] that holds a crossing of the surface.

// Binary refinement: halve the bracket, keeping the half with the sign change (Policarpo et al.
// 2005). From the whole slab [0, 1] it finds *a* crossing, not necessarily the first.
float binaryRefine(ReliefRay ray, Bracket b, int steps) {
    for (int i = 0; i < steps; i++) {
        float mid = 0.5 * (b.above + b.below);
        if (rayGap(ray, mid) >= 0.0) {
            b.below = mid;
        } else {
            b.above = mid;
        }
    }
    return b.below;
}

// Binary search of the whole slab, the survey's "binary search" on its own: the entry point
// when the ray touches the surface there, else bisection of [0, 1].
float binarySearch(ReliefRay ray, int steps) {
    if (rayGap(ray, 0.0) >= 0.0) {
        return 0.0;
    }
    return binaryRefine(ray, Bracket(0.0, 1.0, 0.0, 0.0), steps);  // binaryRefine needs no gaps
}

// Secant refinement: intersect the chord between the bracket ends with the ray and keep the
// sub-bracket that still holds the crossing (Risser, Shah, Pattanaik 2007; one step is POM's
// linear interpolation, Tatarchuk 2006). The ends' gaps come with the bracket, and the last
// intersection is the answer, so ``steps`` intersections cost ``steps - 1`` fetches.
float secantRefine(ReliefRay ray, Bracket b, int steps) {
    float t = b.below;
    for (int i = 0; i < steps; i++) {
        float denominator = b.gapBelow - b.gapAbove;
        if (denominator <= 1e-7) {
            break;
        }
        t = b.above + (b.below - b.above) * (-b.gapAbove) / denominator;
        if (i == steps - 1) {
            break;
        }
        float gap = rayGap(ray, t);
        if (gap >= 0.0) {
            b.below = t;
            b.gapBelow = gap;
        } else {
            b.above = t;
            b.gapAbove = gap;
        }
    }
    return t;
}
