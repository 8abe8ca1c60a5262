// Linear search (ray marching): fixed steps from the top of the slab to the first sample on or
// below the surface (Policarpo, Oliveira, Comba 2005; McGuire & McGuire 2005). Safe only when a
// step is no wider than the thinnest feature; misses thinner ones.
// The entry sample (t = 0) is tested too: where H = 1 the ray touches the surface there.
// The bracket keeps both gaps, so a secant refinement starts without fetching them again.
Bracket linearSearch(ReliefRay ray, int steps) {
    float dt = 1.0 / float(steps);
    Bracket b = Bracket(1.0 - dt, 1.0, -dt, 0.0);  // unused: the sample at t = 1 is always on or below
    float previousT = 0.0;
    float previousGap = 0.0;
    for (int i = 0; i <= steps; i++) {
        float t = float(i) * dt;
        float gap = rayGap(ray, t);
        if (gap >= 0.0) {
            b = i == 0 ? Bracket(0.0, 0.0, gap, gap) : Bracket(previousT, t, previousGap, gap);
            break;
        }
        previousT = t;
        previousGap = gap;
    }
    return b;
}
