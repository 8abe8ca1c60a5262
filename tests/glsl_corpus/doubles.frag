#version 400
// double, dvec and dmat: computed in float on this path, same image as the float program.
uniform double scale = 2.0lf;
out vec4 result;
void main() {
    dvec2 v = dvec2(0.25lf, 0.125LF) * scale;
    dmat2 m = dmat2(1.0);
    double s = dot(m * v, dvec2(1.0));
    result = abs(s - 0.75) < 1e-6 ? vec4(0.0, 1.0, 0.0, 1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
