#version 330
in float height;
out float grey;
void main() {
    grey = height;
}
